// The 3D view (three.js): everything fixed to the target in one group that is the identity in
// frame N and the target's world pose in frame W; each log's quadrotor (its body box with four
// rotor discs) at its true pose, its flown path, its estimate and a fading trail.
import * as THREE from 'three';
import { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';
import { estimateInWorld, interleave } from './data.js';

THREE.Object3D.DEFAULT_UP.set(0, 0, 1);  // W and N have z up

const kTrailSeconds = 2.0;
const kTrailOpacities = [0.12, 0.3, 0.55, 0.9];
const kTrailPieces = kTrailOpacities.length;

// A WebGL 2 canvas for the view, and whether it draws in software (SwiftShader, llvmpipe: a
// headless browser, a machine without a GPU). In software the probe's own context (no
// multisampling, which costs more than it gives there) becomes the view's, so the page pays
// for one context, not two; on a GPU the view makes its own, antialiased.
export function webglSupport() {
  try {
    const canvas = document.createElement('canvas');
    const gl = canvas.getContext('webgl2', { alpha: false, depth: true, stencil: false, antialias: false,
      premultipliedAlpha: true, preserveDrawingBuffer: false });
    if (!gl) return null;
    const info = gl.getExtension('WEBGL_debug_renderer_info');
    const renderer = String(gl.getParameter(info ? info.UNMASKED_RENDERER_WEBGL : gl.RENDERER));
    if (/swiftshader|llvmpipe|software/i.test(renderer)) return { software: true, canvas, context: gl };
    gl.getExtension('WEBGL_lose_context')?.loseContext();
    return { software: false };
  } catch (e) {
    return null;
  }
}

function line(positions, colour, options = {}) {
  const geometry = new THREE.BufferGeometry();
  geometry.setAttribute('position', new THREE.BufferAttribute(positions, 3));
  const material = lineMaterial(colour, options.opacity ?? 1);
  const object = options.loop ? new THREE.LineLoop(geometry, material) : new THREE.Line(geometry, material);
  object.frustumCulled = false;
  return object;
}

// Every material is transparent (blended), even at opacity 1: three.js builds an opaque and a
// transparent material into different shader programs, and a software renderer compiles each
// program (and its pipeline) before the first frame, so one program per material type
// (lines, lit meshes) halves that wait. An opaque object blended at opacity 1 looks the same.
function lineMaterial(colour, opacity = 1) {
  return new THREE.LineBasicMaterial({ color: colour, transparent: true, opacity });
}

function meshMaterial(colour, opacity = 1) {
  return new THREE.MeshLambertMaterial({ color: colour, transparent: true, opacity });
}

// Line segments of one colour: the grids and axes use the lines' one shader program, not the
// vertex-colour helpers'.
function segments(points, colour) {
  const geometry = new THREE.BufferGeometry();
  geometry.setAttribute('position', new THREE.BufferAttribute(new Float32Array(points), 3));
  return new THREE.LineSegments(geometry, lineMaterial(colour));
}

function grid(size, divisions, colour) {
  const points = [], half = size / 2;
  for (let i = 0; i <= divisions; ++i) {
    const u = -half + (size * i) / divisions;
    points.push(u, -half, 0, u, half, 0, -half, u, 0, half, u, 0);
  }
  return segments(points, colour);
}

function axes(length) {
  const group = new THREE.Group();
  group.add(segments([0, 0, 0, length, 0, 0], 0xd6402b), segments([0, 0, 0, 0, length, 0], 0x2a9d3f),
    segments([0, 0, 0, 0, 0, length], 0x1f6fd1));
  return group;
}

function quaternionOfRotationVector(r) {
  const angle = Math.hypot(r[0], r[1], r[2]);
  const q = new THREE.Quaternion();
  if (angle > 0) q.setFromAxisAngle(new THREE.Vector3(r[0] / angle, r[1] / angle, r[2] / angle), angle);
  return q;
}

function boxColour(name) {
  if (/pad/i.test(name)) return 0x2f9e8f;
  if (/post/i.test(name)) return 0x8a9099;
  return 0x5b6573;
}

// The quadrotor: its body box (the clearance check's box, see-through), four rotor discs and a
// nose cone along body x.
function makeQuadrotor(size, colour) {
  const group = new THREE.Group();
  const [sx, sy, sz] = size;
  const body = new THREE.Mesh(new THREE.BoxGeometry(sx, sy, sz),
    meshMaterial(colour, 0.35));
  body.name = 'body';
  group.add(body);
  const edges = new THREE.LineSegments(new THREE.EdgesGeometry(body.geometry), lineMaterial(colour));
  group.add(edges);
  const radius = Math.min(sx, sy) / 4;
  const discGeometry = new THREE.CylinderGeometry(radius * 0.95, radius * 0.95, 0.004, 32);
  discGeometry.rotateX(Math.PI / 2);  // the cylinder's axis is y; rotors spin about body z
  const discMaterial = meshMaterial(0x22262b);
  for (const [x, y] of [[1, 1], [1, -1], [-1, -1], [-1, 1]]) {
    const disc = new THREE.Mesh(discGeometry, discMaterial);
    disc.position.set(x * (sx / 2 - radius), y * (sy / 2 - radius), sz / 2 - 0.002);
    disc.name = 'rotor';
    group.add(disc);
  }
  const nose = new THREE.Mesh(new THREE.ConeGeometry(0.015, 0.05, 12), meshMaterial(0xd62728));
  nose.rotation.z = -Math.PI / 2;  // the cone points along y; turn it to +x
  nose.position.set(sx / 2 + 0.02, 0, 0);
  group.add(nose);
  return group;
}

export class View3D {
  constructor(container, data, support) {
    this.container = container;
    this.data = data;
    this.logs = data.logs;
    this.view = 'N';
    this.follow = 'vehicle';
    this.indices = this.logs.map(() => 0);
    this.renderer = support.context ? new THREE.WebGLRenderer({ canvas: support.canvas, context: support.context })
      : new THREE.WebGLRenderer({ antialias: true });
    this.renderer.setPixelRatio(Math.min(window.devicePixelRatio || 1, 2));
    container.appendChild(this.renderer.domElement);
    this.scene = new THREE.Scene();
    this.scene.background = new THREE.Color(0xf3f5f8);
    this.scene.add(new THREE.HemisphereLight(0xffffff, 0x8090a0, 2.2));
    const sun = new THREE.DirectionalLight(0xffffff, 1.6);
    sun.position.set(3, -4, 8);
    this.scene.add(sun);

    this.frameN = new THREE.Group();
    this.frameN.name = 'frame N';
    this.scene.add(this.frameN);
    this.frameN.add(axes(0.4));
    this.buildSceneObjects();
    this.buildReference();
    this.buildLogs();
    this.buildGrids();

    const { clientWidth: w, clientHeight: h } = container;
    this.camera = new THREE.PerspectiveCamera(45, Math.max(w, 1) / Math.max(h, 1), 0.01, 5000);
    this.controls = new OrbitControls(this.camera, this.renderer.domElement);
    this.controls.addEventListener('change', () => this.requestRender());
    this.fitCamera();
    this.focus = new THREE.Vector3();
    new ResizeObserver(() => this.resize()).observe(container);
    this.update(this.indices);  // the poses, paths and trails of the first row
    this.resize();  // sizes the canvas and draws the first frame now
    // Hand the first frame to the GPU now: a software renderer compiles the programs and draws
    // while the page builds its plots, instead of when the page is first composited.
    this.renderer.getContext().flush();
  }

  buildSceneObjects() {
    const scene = this.data.scene;
    this.sceneObjects = [];
    if (!scene) {
      // No scene: a stand-in for the vehicle (the shipped scenes' 1.0 x 0.7 x 0.4 m, below the pad at N's origin).
      const box = new THREE.Mesh(new THREE.BoxGeometry(1.0, 0.7, 0.4),
        meshMaterial(0x5b6573, 0.5));
      box.position.set(0, 0, -0.2);
      box.name = 'vehicle (stand-in: no scene given)';
      this.frameN.add(box);
      this.groundN = -0.4;
      return;
    }
    let lowest = 0;
    const ringMaterial = meshMaterial(0xe39b1b);
    for (const ring of scene.rings) {
      const tube = ring.tube_thickness_m / 2;
      const mesh = new THREE.Mesh(new THREE.TorusGeometry(ring.inner_diameter_m / 2 + tube, tube, 12, 72), ringMaterial);
      mesh.position.set(...ring.centre_N_m);
      mesh.quaternion.setFromUnitVectors(new THREE.Vector3(0, 0, 1), new THREE.Vector3(...ring.normal_N));  // the torus' axis is z
      mesh.name = ring.name;
      mesh.userData = { kind: 'ring', config: ring };
      this.frameN.add(mesh);
      this.sceneObjects.push(mesh);
      lowest = Math.min(lowest, ring.centre_N_m[2] - ring.inner_diameter_m / 2 - 2 * tube);
    }
    for (const box of scene.boxes) {
      const geometry = new THREE.BoxGeometry(...box.size_m);
      const mesh = new THREE.Mesh(geometry, meshMaterial(boxColour(box.name)));
      mesh.position.set(...box.centre_N_m);
      mesh.quaternion.copy(quaternionOfRotationVector(box.rotation_N_rad));
      mesh.add(new THREE.LineSegments(new THREE.EdgesGeometry(geometry), lineMaterial(0x30363d)));
      mesh.name = box.name;
      mesh.userData = { kind: 'box', config: box };
      this.frameN.add(mesh);
      this.sceneObjects.push(mesh);
      lowest = Math.min(lowest, box.centre_N_m[2] - Math.hypot(...box.size_m) / 2);
    }
    this.groundN = lowest;
  }

  buildReference() {
    const reference = this.data.reference;
    const positions = reference ? reference.p : interleave(this.logs[0], 'ref_p');
    this.referenceLine = line(positions, 0x111111, { opacity: 0.55, loop: reference && reference.periodic });
    this.referenceLine.name = 'reference path';
    this.frameN.add(this.referenceLine);  // fixed in N: it drives with the vehicle in W
  }

  buildLogs() {
    this.tracks = this.logs.map((log) => {
      const colour = new THREE.Color(log.colour);
      const quad = makeQuadrotor(this.data.body_size_m, colour);
      quad.name = 'quadrotor ' + log.index;
      this.scene.add(quad);
      const paths = {
        N: { flown: interleave(log, 'rel_true_p'), estimate: interleave(log, 'rel_est_p') },
        W: { flown: interleave(log, 'quad_w_p'), estimate: estimateInWorld(log) },
      };
      const lines = {};
      for (const view of ['N', 'W']) {
        const flown = line(paths[view].flown, colour, { opacity: 0.9 });
        flown.renderOrder = 1;  // over the noisier estimate
        const estimate = line(paths[view].estimate, colour, { opacity: 0.18 });
        flown.name = `flown path ${log.index} ${view}`;
        estimate.name = `estimate ${log.index} ${view}`;
        this.scene.add(flown, estimate);
        lines[view] = { flown, estimate };
      }
      // The trail: the last two seconds in pieces of rising opacity, oldest first.
      const pieceLength = Math.max(2, Math.round(kTrailSeconds / log.period / kTrailPieces) + 1);
      const trail = kTrailOpacities.map((opacity, k) => {
        const piece = line(new Float32Array(3 * pieceLength), colour, { opacity });
        piece.name = `trail ${log.index} ${k}`;
        this.scene.add(piece);
        return piece;
      });
      return { log, quad, paths, lines, trail, pieceLength };
    });
  }

  buildGrids() {
    const n = grid(8, 16, 0xd0d6dd);
    n.position.z = this.groundN;
    this.gridN = n;
    // W: a grid under the vehicle's whole drive.
    let min = [Infinity, Infinity, Infinity], max = [-Infinity, -Infinity, -Infinity];
    for (const log of this.logs)
      for (let i = 0; i < log.rows; ++i)
        ['x', 'y', 'z'].forEach((a, k) => {
          const v = log.c['target_w_p' + a][i];
          min[k] = Math.min(min[k], v);
          max[k] = Math.max(max[k], v);
        });
    const span = Math.max(8, Math.ceil(Math.max(max[0] - min[0], max[1] - min[1]) + 6));
    const w = grid(span, Math.min(200, span * 2), 0xd0d6dd);
    w.position.set((min[0] + max[0]) / 2, (min[1] + max[1]) / 2, min[2] + this.groundN);
    this.gridW = w;
    this.scene.add(n, w);
  }

  fitCamera() {
    const box = new THREE.Box3().setFromObject(this.frameN);
    for (const track of this.tracks) box.expandByObject(track.lines.N.flown);
    const sphere = box.getBoundingSphere(new THREE.Sphere());
    const direction = new THREE.Vector3(-0.9, -1.6, 1.05).normalize();
    const distance = (sphere.radius / Math.sin((this.camera.fov * Math.PI) / 360)) * 0.8;
    this.camera.position.copy(sphere.center).addScaledVector(direction, distance);
    this.controls.target.copy(sphere.center);
    this.controls.update();
  }

  // The transform of N's content in the current view: identity in N, the target's pose in W.
  frameTransform(view) {
    const m = new THREE.Matrix4();
    if (view === 'W') {
      const c = this.logs[0].c, i = this.indices[0];
      m.compose(new THREE.Vector3(c.target_w_px[i], c.target_w_py[i], c.target_w_pz[i]),
        new THREE.Quaternion(c.target_w_qx[i], c.target_w_qy[i], c.target_w_qz[i], c.target_w_qw[i]), new THREE.Vector3(1, 1, 1));
    }
    return m;
  }

  setView(view) {
    if (view === this.view) return;
    // Keep the picture: move the camera with the change of frame.
    const change = this.frameTransform(view).multiply(this.frameTransform(this.view).invert());
    this.camera.position.applyMatrix4(change);
    this.controls.target.applyMatrix4(change);
    this.camera.up.set(0, 0, 1);
    this.view = view;
    this.update(this.indices, true);
  }

  setFollow(mode) {
    this.follow = mode;
    const focus = this.focusPoint();
    if (mode === 'quadrotor') {
      this.camera.position.add(focus.clone().sub(this.controls.target));
      this.controls.target.copy(focus);
    }
    this.focus.copy(focus);
    this.controls.update();
    this.requestRender();
  }

  focusPoint() {
    if (this.follow === 'quadrotor') return this.tracks[0].quad.position.clone();
    return this.frameN.position.clone();
  }

  update(indices, viewChanged = false) {
    // The page's first seek lands on the rows the constructor drew: nothing to draw again.
    if (!viewChanged && this.frames && indices.length === this.indices.length && indices.every((i, k) => i === this.indices[k])) return;
    this.indices = indices.slice();
    const view = this.view;
    for (const track of this.tracks) {
      const c = track.log.c, i = indices[track.log.index];
      if (view === 'N') {
        track.quad.position.set(c.rel_true_px[i], c.rel_true_py[i], c.rel_true_pz[i]);
        track.quad.quaternion.set(c.rel_true_qx[i], c.rel_true_qy[i], c.rel_true_qz[i], c.rel_true_qw[i]);
      } else {
        track.quad.position.set(c.quad_w_px[i], c.quad_w_py[i], c.quad_w_pz[i]);
        track.quad.quaternion.set(c.quad_w_qx[i], c.quad_w_qy[i], c.quad_w_qz[i], c.quad_w_qw[i]);
      }
      for (const v of ['N', 'W']) {
        track.lines[v].flown.visible = track.lines[v].estimate.visible = v === view;
        track.lines[v].flown.geometry.setDrawRange(0, i + 1);
        track.lines[v].estimate.geometry.setDrawRange(0, i + 1);
      }
      // The trail: the last two seconds; before the start it waits at the first point.
      const source = track.paths[view].flown;
      const n = track.pieceLength;
      track.trail.forEach((piece, k) => {
        const position = piece.geometry.attributes.position;
        const first = i - (kTrailPieces - k) * (n - 1);  // pieces share their end points
        for (let j = 0; j < n; ++j) {
          const r = Math.min(Math.max(0, first + j), i);
          position.array[3 * j] = source[3 * r];
          position.array[3 * j + 1] = source[3 * r + 1];
          position.array[3 * j + 2] = source[3 * r + 2];
        }
        position.needsUpdate = true;
      });
    }
    const frame = this.frameTransform(view);
    frame.decompose(this.frameN.position, this.frameN.quaternion, this.frameN.scale);
    this.gridN.visible = view === 'N';
    this.gridW.visible = view === 'W';
    // Follow: move the camera with its focus (the vehicle, or the first log's quadrotor).
    const focus = this.focusPoint();
    if (this.follow !== 'off' && !viewChanged) {
      const delta = focus.clone().sub(this.focus);
      this.camera.position.add(delta);
      this.controls.target.add(delta);
      this.controls.update();
    }
    this.focus.copy(focus);
    this.requestRender();
  }

  resize() {
    const { clientWidth: w, clientHeight: h } = this.container;
    if (!w || !h || (w === this.width && h === this.height)) return;  // the observer's first call repeats the constructor's
    this.width = w;
    this.height = h;
    this.renderer.setSize(w, h, false);
    this.renderer.domElement.style.width = '100%';
    this.renderer.domElement.style.height = '100%';
    this.camera.aspect = w / h;
    this.camera.updateProjectionMatrix();
    this.render();
  }

  requestRender() {
    if (this.pending) return;
    this.pending = requestAnimationFrame(() => {
      this.pending = 0;
      this.render();
    });
  }

  render() {
    if (this.pending) {  // drawn now: a frame already requested would draw the same again
      cancelAnimationFrame(this.pending);
      this.pending = 0;
    }
    this.renderer.render(this.scene, this.camera);
    this.frames = (this.frames || 0) + 1;
  }

  // For the tests and the header: what is drawn, read back from the scene graph.
  poseOf(object) {
    object.updateWorldMatrix(true, false);
    const p = new THREE.Vector3(), q = new THREE.Quaternion(), s = new THREE.Vector3();
    object.matrixWorld.decompose(p, q, s);
    return { position: [p.x, p.y, p.z], quaternion: [q.w, q.x, q.y, q.z] };
  }
}
