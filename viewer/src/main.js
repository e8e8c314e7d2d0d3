// The p4d view page (docs/cli.md, `p4d view`): the data `p4d view` embeds in the HTML (a JSON description in
// #p4d-meta, the arrays base64 in #p4d-data) drawn with three.js — the fused point cloud of the current frame, the
// tracks with trails, camera frustums, a timeline, orbit controls, toggles and a legend. Bundled by esbuild into one
// script that p4d inlines: the page opens offline from the one file. URL hash: #frame=K&play=0 (tests, links).
import * as THREE from "three";
import { OrbitControls } from "three/examples/jsm/controls/OrbitControls.js";

const LABELS = { 0: ["unknown", 0x9e9e9e], 1: ["background", 0x4f83cc], 2: ["robot", 0xf28e2b], 3: ["object", 0x59a14f] };
const HIDDEN_GREY = 0x777777;
const TRAIL_FRAMES = 10;
const FRUSTUM_DEPTH_M = 0.08;

const meta = JSON.parse(document.getElementById("p4d-meta").textContent);
const bytes = Uint8Array.from(atob(document.getElementById("p4d-data").textContent.trim()), (c) => c.charCodeAt(0));
const view = (type, part) => new type(bytes.buffer, part.offset, part.count);
const dequantise = (q, i, origin, scale) => [origin[0] + q[3 * i] * scale, origin[1] + q[3 * i + 1] * scale,
                                             origin[2] + q[3 * i + 2] * scale];

const hash = new URLSearchParams(location.hash.slice(1));
const state = { frame: Math.min(meta.frames - 1, Number(hash.get("frame") || 0)), playing: hash.get("play") !== "0",
                speed: 1, colour: "label", hidden: "grey", labels: { 0: true, 1: true, 2: true, 3: true },
                cameras: meta.cameras.map(() => true) };

const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
renderer.setPixelRatio(window.devicePixelRatio);
renderer.setSize(window.innerWidth, window.innerHeight);
document.body.appendChild(renderer.domElement);
const scene = new THREE.Scene();
scene.background = new THREE.Color(0x15171c);
const camera = new THREE.PerspectiveCamera(50, window.innerWidth / window.innerHeight, 0.01, 100);
camera.up.set(0, 0, 1);
const controls = new OrbitControls(camera, renderer.domElement);
// Frames a box: the robot's and the objects' tracks first (meta.focus), the whole scene a click away.
// `distance`: the camera's distance in extents of the box (the action is framed with room around it).
const frameBox = (box, distance) => {
  const [lo, hi] = [box.min, box.max];
  const centre = new THREE.Vector3((lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, (lo[2] + hi[2]) / 2);
  const extent = distance * Math.max(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2], 0.1);
  camera.position.copy(centre).add(new THREE.Vector3(1.1 * extent, -1.1 * extent, 0.8 * extent));
  controls.target.copy(centre);
  controls.update();
};
const kActionDistance = 1.5, kSceneDistance = 1;
frameBox(meta.focus || meta.bounds, kActionDistance);

// The fused cloud: per camera and frame a slice of one quantised array.
const cloud = meta.cloud;
const cloudPositions = view(Int16Array, cloud.positions), cloudColours = view(Uint8Array, cloud.colours);
const cloudGeometry = new THREE.BufferGeometry();
const cloudPoints = new THREE.Points(cloudGeometry, new THREE.PointsMaterial({ size: 2, sizeAttenuation: false,
                                                                                vertexColors: true }));
scene.add(cloudPoints);

function updateCloud() {
  const slices = cloud.slices[state.frame].filter((s, c) => state.cameras[c]);
  const count = slices.reduce((n, s) => n + s[1], 0);
  const positions = new Float32Array(3 * count), colours = new Float32Array(3 * count);
  let k = 0;
  for (const [start, n] of slices) {
    for (let i = start; i < start + n; ++i, ++k) {
      positions.set(dequantise(cloudPositions, i, cloud.origin, cloud.scale), 3 * k);
      for (let j = 0; j < 3; ++j) colours[3 * k + j] = cloudColours[3 * i + j] / 255;
    }
  }
  cloudGeometry.setAttribute("position", new THREE.BufferAttribute(positions, 3));
  cloudGeometry.setAttribute("color", new THREE.BufferAttribute(colours, 3));
}

// Tracks: dots at the current frame, trails over the last TRAIL_FRAMES frames, error lines to the ground truth.
const trackSets = meta.tracks.map((t) => ({ ...t, points: view(Int16Array, t.points), visible: view(Uint8Array, t.visible),
                                            labels: view(Uint8Array, t.labels), geometry: new THREE.BufferGeometry(),
                                            trail: new THREE.BufferGeometry() }));
const timeColour = (f) => new THREE.Color().setHSL(0.75 - 0.6 * f / Math.max(1, meta.frames - 1), 0.9, 0.55);
for (const [s, set] of trackSets.entries()) {
  scene.add(new THREE.Points(set.geometry, new THREE.PointsMaterial({ size: s === 0 ? 6 : 4, sizeAttenuation: false,
                                                                      vertexColors: true })));
  scene.add(new THREE.LineSegments(set.trail, new THREE.LineBasicMaterial({ vertexColors: true, transparent: true,
                                                                            opacity: 0.7 })));
}
const errorGeometry = new THREE.BufferGeometry();
scene.add(new THREE.LineSegments(errorGeometry, new THREE.LineBasicMaterial({ color: 0xff3b3b })));

function pointAt(set, t, n) { return dequantise(set.points, t * set.num_points + n, set.origin, set.scale); }

function updateTracks() {
  for (const set of trackSets) {
    const dots = [], dotColours = [], trail = [], trailColours = [];
    for (let n = 0; n < set.num_points; ++n) {
      if (!state.labels[set.labels[n]]) continue;
      const visible = set.visible[state.frame * set.num_points + n] !== 0;
      if (!visible && state.hidden === "hide") continue;
      const colour = !visible ? new THREE.Color(HIDDEN_GREY)
                              : state.colour === "label" ? new THREE.Color(LABELS[set.labels[n]][1]) : timeColour(state.frame);
      dots.push(...pointAt(set, state.frame, n));
      dotColours.push(colour.r, colour.g, colour.b);
      for (let t = Math.max(1, state.frame - TRAIL_FRAMES + 1); t <= state.frame; ++t) {
        trail.push(...pointAt(set, t - 1, n), ...pointAt(set, t, n));
        const c = timeColour(t);
        trailColours.push(c.r, c.g, c.b, c.r, c.g, c.b);
      }
    }
    set.geometry.setAttribute("position", new THREE.Float32BufferAttribute(dots, 3));
    set.geometry.setAttribute("color", new THREE.Float32BufferAttribute(dotColours, 3));
    set.trail.setAttribute("position", new THREE.Float32BufferAttribute(trail, 3));
    set.trail.setAttribute("color", new THREE.Float32BufferAttribute(trailColours, 3));
  }
  const errors = [];
  if (trackSets.length === 2 && trackSets[0].num_points === trackSets[1].num_points) {
    for (let n = 0; n < trackSets[0].num_points; ++n) {
      if (state.labels[trackSets[0].labels[n]]) errors.push(...pointAt(trackSets[0], state.frame, n),
                                                              ...pointAt(trackSets[1], state.frame, n));
    }
  }
  errorGeometry.setAttribute("position", new THREE.Float32BufferAttribute(errors, 3));
}

// Camera frustums (OpenCV axes: x right, y down, z forward), posed at every frame for moving cameras.
const frustums = meta.cameras.map((c) => {
  const z = FRUSTUM_DEPTH_M, corners = [[0, 0], [c.width, 0], [c.width, c.height], [0, c.height]]
    .map(([u, v]) => new THREE.Vector3((u - c.cx) / c.fx * z, (v - c.cy) / c.fy * z, z));
  const o = new THREE.Vector3(0, 0, 0), lines = [];
  for (let i = 0; i < 4; ++i) lines.push(o, corners[i], corners[i], corners[(i + 1) % 4]);
  const frustum = new THREE.LineSegments(new THREE.BufferGeometry().setFromPoints(lines),
                                         new THREE.LineBasicMaterial({ color: 0xe8e8e8 }));
  frustum.matrixAutoUpdate = false;
  scene.add(frustum);
  return { frustum, poses: view(Float32Array, c.poses), moving: c.moving };
});

function updateFrustums() {
  frustums.forEach(({ frustum, poses, moving }, c) => {
    const k = moving ? state.frame : 0;
    frustum.matrix.fromArray(Array.from(poses.subarray(16 * k, 16 * k + 16))).transpose();  // row-major in the file
    frustum.visible = state.cameras[c];
  });
}

function draw() {
  updateCloud();
  updateTracks();
  updateFrustums();
  slider.value = state.frame;
  frameLabel.textContent = `frame ${meta.frame_numbers[state.frame]} (${state.frame + 1}/${meta.frames})`;
}

// Controls: timeline, play/pause, speed, colouring, hidden points, camera and label toggles, legend.
const panel = document.getElementById("panel");
const add = (html) => { const e = document.createElement("div"); e.innerHTML = html; panel.appendChild(e); return e; };
add(`<b>${meta.title}</b>`);
add(`frame <button id="frame-action">the action</button> <button id="frame-scene">the whole scene</button>`);
panel.querySelector("#frame-action").onclick = () => { frameBox(meta.focus || meta.bounds, kActionDistance); draw(); };
panel.querySelector("#frame-scene").onclick = () => { frameBox(meta.scene_focus || meta.bounds, kSceneDistance); draw(); };
if (cloud.points_per_frame < cloud.asked_points_per_frame) {  // a long episode: its frames share the page's budget
  add(`<span style="color:#e8b04a">cloud thinned to ${cloud.points_per_frame} points per frame (of ${cloud.asked_points_per_frame}) `
    + `over ${meta.frames} frames, to keep the page small</span>`);
}
const playButton = add(`<button id="play">${state.playing ? "pause" : "play"}</button>
  speed <select id="speed"><option>0.25</option><option>0.5</option><option selected>1</option><option>2</option>
  <option>4</option></select>`);
const slider = add(`<input id="frame" type="range" min="0" max="${meta.frames - 1}" value="0">`).firstChild;
const frameLabel = add("<span></span>").firstChild;
add(`colour <select id="colour"><option value="label">by label</option><option value="time">by time</option></select>
  hidden <select id="hidden"><option value="grey">grey</option><option value="hide">hide</option></select>`);
add("cameras " + meta.cameras.map((c, i) => `<label><input type="checkbox" data-camera="${i}" checked>${c.name}</label>`).join(" "));
add("labels " + Object.entries(LABELS).map(([code, [name, colour]]) =>
  `<label><input type="checkbox" data-label="${code}" checked><span style="color:#${colour.toString(16).padStart(6, "0")}">■</span>${name}</label>`).join(" "));
add(`<span style="color:#777">■</span> hidden &nbsp; trail: <span style="background:linear-gradient(90deg,#8a2be2,#00c3ff,#2dd36f);padding:0 24px"></span> older → now`
    + (trackSets.length === 2 ? ` &nbsp; <span style="color:#ff3b3b">—</span> ${meta.tracks[0].name} to ${meta.tracks[1].name}` : ""));
playButton.querySelector("#play").onclick = (e) => { state.playing = !state.playing; e.target.textContent = state.playing ? "pause" : "play"; };
playButton.querySelector("#speed").onchange = (e) => { state.speed = Number(e.target.value); };
slider.oninput = () => { state.frame = Number(slider.value); draw(); };
panel.querySelector("#colour").onchange = (e) => { state.colour = e.target.value; draw(); };
panel.querySelector("#hidden").onchange = (e) => { state.hidden = e.target.value; draw(); };
panel.querySelectorAll("[data-camera]").forEach((box) => { box.onchange = () => { state.cameras[box.dataset.camera] = box.checked; draw(); }; });
panel.querySelectorAll("[data-label]").forEach((box) => { box.onchange = () => { state.labels[box.dataset.label] = box.checked; draw(); }; });

window.addEventListener("resize", () => {
  camera.aspect = window.innerWidth / window.innerHeight;
  camera.updateProjectionMatrix();
  renderer.setSize(window.innerWidth, window.innerHeight);
});

let last = performance.now(), carry = 0;
function animate(now) {
  requestAnimationFrame(animate);
  if (state.playing) {
    carry += (now - last) / 1000 * meta.fps * state.speed;
    if (carry >= 1) {
      state.frame = (state.frame + Math.floor(carry)) % meta.frames;
      carry -= Math.floor(carry);
      draw();
    }
  }
  last = now;
  controls.update();
  renderer.render(scene, camera);
}
draw();
document.title = meta.title;
document.body.dataset.ready = "1";
requestAnimationFrame(animate);
