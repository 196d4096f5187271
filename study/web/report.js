document.querySelectorAll('.cell').forEach(function(cell){cell.addEventListener('click',function(){
const t=SWEEPS[+cell.dataset.table];const runs=cell.dataset.runs.split(' ').filter(function(x){return x;});
const d=document.getElementById('detail');if(!runs.length){d.textContent='This cell was not run.';return;}
let h='';runs.forEach(function(run){const f=t.rows[run];let cmd=t.replay;
t.columns.forEach(function(c,i){cmd=cmd.split('{'+c+'}').join(f[i]);});
h+='<b>run '+run+'</b><code>'+cmd.replace(/&/g,'&amp;').replace(/</g,'&lt;')+'</code><table><tr>';
t.columns.forEach(function(c){h+='<th>'+c+'</th>';});h+='</tr><tr>';
f.forEach(function(v){h+='<td>'+(v===''?'null':v)+'</td>';});h+='</tr></table>';});
d.innerHTML=h;});});
