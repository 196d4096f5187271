// The 3D view (three.js): everything fixed to the target in one group that is the identity in
// frame N and the target's world pose in frame W; each log's quadrotor (its body box with four
// rotor discs) at its true pose, its flown path, its estimate and a fading trail, and a ring of
// constant screen size around it, so that a 20 cm body in a scene of metres is found at once.
// A NaN estimate (an estimate_nan fault) is a gap in the estimate's path and no estimate cross.
// A real flight's log has no truth: its quadrotor is drawn at the estimate (the state the
// controller ran on) in frame N, and frame W, the world, is not there to show.
import * as THREE from 'three';
import { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';
import { estimateInWorld, interleave } from './data.js';

THREE.Object3D.DEFAULT_UP.set(0, 0, 1);  // W and N have z up

const kTrailSeconds = 2.0;
const kTrailOpacities = [0.12, 0.3, 0.55, 0.9];
const kTrailPieces = kTrailOpacities.length;
const kMarkerRadii_px = [13, 16];
// From behind the vehicle and to its right (y is left), above: a landing comes from behind.
const kDefaultDirection_N = [-0.9, -1.6, 1.05];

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

// The sphere round a line's finite points. A NaN point (an estimate under an estimate_nan
// fault) is a gap in the line, but three.js's own sphere (it orders the blended objects by it)
// would come out NaN, and say so on the console.
function finiteBoundingSphere(positions) {
  const box = new THREE.Box3(), point = new THREE.Vector3();
  for (let i = 0; i < positions.length; i += 3)
    if (Number.isFinite(positions[i]) && Number.isFinite(positions[i + 1]) && Number.isFinite(positions[i + 2]))
      box.expandByPoint(point.set(positions[i], positions[i + 1], positions[i + 2]));
  if (box.isEmpty()) return new THREE.Sphere(new THREE.Vector3(), 0);
  const sphere = new THREE.Sphere(box.getCenter(new THREE.Vector3()), 0);
  for (let i = 0; i < positions.length; i += 3)
    if (Number.isFinite(positions[i]) && Number.isFinite(positions[i + 1]) && Number.isFinite(positions[i + 2]))
      sphere.radius = Math.max(sphere.radius, sphere.center.distanceTo(point.set(positions[i], positions[i + 1], positions[i + 2])));
  return sphere;
}

function line(positions, colour, options = {}) {
  const geometry = new THREE.BufferGeometry();
  geometry.setAttribute('position', new THREE.BufferAttribute(positions, 3));
  if (positions.some((v) => Number.isNaN(v))) geometry.boundingSphere = finiteBoundingSphere(positions);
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

// Two concentric circles of unit and 1.23 radius in the xy plane: scaled and turned to the
// camera each frame, a ring of constant screen size. Lines, so no program of its own.
function makeMarker(colour) {
  const points = [];
  for (const r of kMarkerRadii_px.map((p) => p / kMarkerRadii_px[0]))
    for (let k = 0; k < 48; ++k) {
      const a0 = (2 * Math.PI * k) / 48, a1 = (2 * Math.PI * (k + 1)) / 48;
      points.push(r * Math.cos(a0), r * Math.sin(a0), 0, r * Math.cos(a1), r * Math.sin(a1), 0);
    }
  const marker = segments(points, colour);
  marker.material.depthTest = false;  // seen through what stands in front: it says where the body is
  marker.renderOrder = 2;
  marker.frustumCulled = false;
  return marker;
}

// A cross of three 8 cm bars: where the estimate is now (the head of its faint path).
function makeCross(colour) {
  const h = 0.04;
  const cross = segments([-h, 0, 0, h, 0, 0, 0, -h, 0, 0, h, 0, 0, 0, -h, 0, 0, h], colour);
  cross.frustumCulled = false;
  return cross;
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
    this.markers = true;
    this.indices = this.logs.map(() => 0);
    // Frame W needs the world truth of every log (the vehicle drawn is the first's).
    this.worldAvailable = this.logs.every((log) => log.truth);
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
    this.controls.addEventListener('start', () => { this.framed = false; });  // the user moves the camera: keep it
    this.focus = new THREE.Vector3();
    this.update(this.indices);  // the poses, paths and trails of the first row
    this.resetCamera();  // the whole flight in view
    new ResizeObserver(() => this.resize()).observe(container);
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
      // Without truth: the estimate as the path, the measurements (fainter) beside it.
      const paths = log.truth ? {
        N: { flown: interleave(log, 'rel_true_p'), estimate: interleave(log, 'rel_est_p') },
        W: { flown: interleave(log, 'quad_w_p'), estimate: estimateInWorld(log) },
      } : { N: { flown: interleave(log, 'rel_est_p'), estimate: interleave(log, 'meas_p') } };
      const lines = {};
      for (const view of Object.keys(paths)) {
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
      const marker = makeMarker(colour);
      marker.name = `marker ${log.index}`;
      this.scene.add(marker);
      // The estimate now, at its path's head; hidden on a row where it is NaN (an estimate_nan
      // fault: the controller had none), never drawn at a stale or made-up point.
      const estimateMarker = makeCross(colour);
      estimateMarker.name = `estimate marker ${log.index}`;
      this.scene.add(estimateMarker);
      // The pose drawn in N: the truth, or the estimate of a real flight.
      const pose = log.truth ? 'rel_true_' : 'rel_est_';
      return { log, quad, paths, lines, trail, pieceLength, marker, estimateMarker, pose };
    });
  }

  buildGrids() {
    const n = grid(8, 16, 0xd0d6dd);
    n.position.z = this.groundN;
    this.gridN = n;
    // W: a grid under the vehicle's whole drive.
    this.scene.add(n);
    if (!this.worldAvailable) return;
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
    this.scene.add(w);
  }

  // What everything fixed to N spans in N: the scene (or the stand-in), the reference and every
  // flight's whole path. Computed once: the content is rigid in N.
  contentN() {
    if (this.content) return this.content;
    const box = new THREE.Box3();
    const point = new THREE.Vector3();
    const frame = this.frameN;
    const saved = [frame.position.clone(), frame.quaternion.clone()];
    frame.position.set(0, 0, 0);
    frame.quaternion.identity();
    frame.updateMatrixWorld(true);
    box.setFromObject(frame);
    frame.position.copy(saved[0]);
    frame.quaternion.copy(saved[1]);
    frame.updateMatrixWorld(true);
    let reach = 0;  // the farthest point from N's origin
    for (const track of this.tracks) {
      const p = track.paths.N.flown;
      for (let i = 0; i < p.length; i += 3) {
        point.set(p[i], p[i + 1], p[i + 2]);
        box.expandByPoint(point);
        reach = Math.max(reach, point.length());
      }
    }
    for (const corner of [box.min, box.max].flatMap((a) => [box.min, box.max].flatMap((b) => [box.min, box.max].map((c) => [a.x, b.y, c.z]))))
      reach = Math.max(reach, Math.hypot(...corner));
    this.content = { box, sphere: box.getBoundingSphere(new THREE.Sphere()), reach };
    return this.content;
  }

  // The sphere that holds the vehicle and every quadrotor at any time, in the view's frame:
  // in N the content's; in W, where the vehicle turns under a camera that only moves with it,
  // the ball around the focus (the vehicle, or the quadrotor followed) that holds the content
  // in every heading.
  framingSphere() {
    const content = this.contentN();
    if (this.view === 'N' && this.follow !== 'quadrotor') return content.sphere.clone();
    return new THREE.Sphere(this.focusPoint(), Math.max(content.reach, 0.5));
  }

  // The camera on the framing sphere from `direction` (from the centre towards the camera), at
  // the distance where the sphere fits both the height and the width of the view.
  frame(direction) {
    const sphere = this.framingSphere();
    const halfV = (this.camera.fov * Math.PI) / 360;
    const halfH = Math.atan(Math.tan(halfV) * this.camera.aspect);
    const distance = (1.05 * sphere.radius) / Math.sin(Math.min(halfV, halfH));
    this.camera.up.set(0, 0, 1);
    this.camera.position.copy(sphere.center).addScaledVector(direction.clone().normalize(), distance);
    this.controls.target.copy(sphere.center);
    this.controls.update();
    this.focus.copy(this.focusPoint());
    this.framed = true;
    this.requestRender();
  }

  // The direction the camera looks from now, from its target.
  direction() {
    const d = this.camera.position.clone().sub(this.controls.target);
    return d.lengthSq() > 0 ? d.normalize() : new THREE.Vector3(...kDefaultDirection_N).normalize();
  }

  // The default direction, fixed to the vehicle (in W turned with it to the current heading).
  resetCamera() {
    const direction = new THREE.Vector3(...kDefaultDirection_N).normalize();
    if (this.view === 'W') direction.applyQuaternion(this.frameN.quaternion);
    this.frame(direction);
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

  // Switches the frame and frames the vehicle and the quadrotors again, seen from the side
  // they were seen from (the direction turned with the change of frame). Refused (false) for
  // W when a log has no world truth.
  setView(view) {
    if (view === 'W' && !this.worldAvailable) return false;
    if (view === this.view) return true;
    const turn = new THREE.Quaternion();
    new THREE.Matrix4().extractRotation(this.frameTransform(view).multiply(this.frameTransform(this.view).invert())).decompose(
      new THREE.Vector3(), turn, new THREE.Vector3());
    const direction = this.direction().applyQuaternion(turn);
    this.view = view;
    this.update(this.indices, true);
    this.frame(direction);
    return true;
  }

  // A follow mode frames its focus with what it follows; "camera fixed" leaves the camera.
  setFollow(mode) {
    this.follow = mode;
    if (mode === 'off') this.focus.copy(this.focusPoint());
    else this.frame(this.direction());
  }

  setMarkers(on) {
    this.markers = on;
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
        const p = track.pose;
        track.quad.position.set(c[p + 'px'][i], c[p + 'py'][i], c[p + 'pz'][i]);
        track.quad.quaternion.set(c[p + 'qx'][i], c[p + 'qy'][i], c[p + 'qz'][i], c[p + 'qw'][i]);
      } else {
        track.quad.position.set(c.quad_w_px[i], c.quad_w_py[i], c.quad_w_pz[i]);
        track.quad.quaternion.set(c.quad_w_qx[i], c.quad_w_qy[i], c.quad_w_qz[i], c.quad_w_qw[i]);
      }
      for (const v of Object.keys(track.lines)) {
        track.lines[v].flown.visible = track.lines[v].estimate.visible = v === view;
        track.lines[v].flown.geometry.setDrawRange(0, i + 1);
        track.lines[v].estimate.geometry.setDrawRange(0, i + 1);
      }
      const e = track.paths[view].estimate, ex = e[3 * i], ey = e[3 * i + 1], ez = e[3 * i + 2];
      track.estimateMarker.visible = Number.isFinite(ex) && Number.isFinite(ey) && Number.isFinite(ez);
      if (track.estimateMarker.visible) track.estimateMarker.position.set(ex, ey, ez);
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
    if (this.gridW) this.gridW.visible = view === 'W';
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
    if (this.framed) this.frame(this.direction());  // the framing fits the new shape, until the user moves the camera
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
    this.placeMarkers();
    this.renderer.render(this.scene, this.camera);
    this.frames = (this.frames || 0) + 1;
  }

  // Each marker on its quadrotor, facing the camera, its radius kMarkerRadii_px[0] on screen.
  placeMarkers() {
    const height = this.height || this.container.clientHeight || 1;
    const perPixel = (2 * Math.tan((this.camera.fov * Math.PI) / 360)) / height;  // at unit distance
    for (const track of this.tracks) {
      track.marker.visible = this.markers;
      if (!this.markers) continue;
      track.marker.position.copy(track.quad.position);
      track.marker.quaternion.copy(this.camera.quaternion);
      const distance = track.quad.position.distanceTo(this.camera.position);
      track.marker.scale.setScalar(Math.max(distance, 1e-6) * perPixel * kMarkerRadii_px[0]);
    }
  }

  // For the tests: a point of the current view's frame in normalised device coordinates
  // (inside the view when x and y are in [-1, 1] and z in [-1, 1]).
  project(position) {
    this.camera.updateMatrixWorld();
    const p = new THREE.Vector3(...position).project(this.camera);
    return [p.x, p.y, p.z];
  }

  // For the tests: the frame as drawn, read back right after drawing it (the drawing buffer
  // is not kept after the page is composited), bottom row first, RGBA.
  readPixels() {
    this.render();
    const gl = this.renderer.getContext();
    const width = gl.drawingBufferWidth, height = gl.drawingBufferHeight;
    const pixels = new Uint8Array(width * height * 4);
    gl.readPixels(0, 0, width, height, gl.RGBA, gl.UNSIGNED_BYTE, pixels);
    return { width, height, pixels };
  }

  // For the tests and the header: what is drawn, read back from the scene graph.
  poseOf(object) {
    object.updateWorldMatrix(true, false);
    const p = new THREE.Vector3(), q = new THREE.Quaternion(), s = new THREE.Vector3();
    object.matrixWorld.decompose(p, q, s);
    return { position: [p.x, p.y, p.z], quaternion: [q.w, q.x, q.y, q.z] };
  }
}
