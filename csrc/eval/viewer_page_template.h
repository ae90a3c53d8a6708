// The viewer page (viewer_page.h) without its data: HTML, CSS and our WebGL 1 code. viewer_page.cpp replaces the
// one line "@VIEWER_DATA@" with the JSON of the run:
//   {"title", "points_total", "points" (base64 float32 xyz), "colours" (base64 uint8 rgb),
//    "trajectory" (base64 float32 [tx ty tz qx qy qz qw] camera→world per frame), "ground_truth" (base64 float32 xyz
//    or ""), "keyframes": [{"frame", "pose" [7], "camera" [fx fy cx cy w h], "image" (data: URL)}]}
// World axes are those of the first camera (x right, y down, z forward), so "up" on screen is −y.
#pragma once

namespace fslam::eval::detail {

inline constexpr const char* kViewerPageTemplate = R"VIEWER(<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>fslam viewer</title>
<style>
html, body { margin: 0; height: 100%; overflow: hidden; background: #1e1e24; color: #ddd; font: 13px sans-serif; }
canvas { display: block; width: 100%; height: 100%; }
.box { position: absolute; top: 8px; background: rgba(0, 0, 0, 0.65); padding: 8px; border-radius: 4px; }
#panel { left: 8px; max-width: 320px; }
#keyframe { right: 8px; display: none; }
#keyframe img { width: 256px; image-rendering: pixelated; display: block; margin-top: 4px; }
#errors { color: #ff6666; white-space: pre-wrap; margin: 0; }
input[type=range] { width: 150px; vertical-align: middle; }
.hint { color: #999; margin-top: 4px; }
</style>
</head>
<body data-status="loading">
<canvas id="view"></canvas>
<div id="panel" class="box">
  <b id="title"></b><br>
  <span id="counts"></span><br>
  point size <input id="point_size" type="range" min="1" max="12" value="3"><br>
  frame <input id="frame" type="range" min="0" max="0" value="0"> <span id="frame_label"></span>
  <button id="play">play</button><br>
  <label><input id="show_cloud" type="checkbox" checked> cloud</label>
  <label><input id="show_trajectory" type="checkbox" checked> <span style="color:#ff9919">estimate</span></label>
  <label><input id="show_ground_truth" type="checkbox" checked> <span style="color:#33e64d">ground truth</span></label>
  <label><input id="show_keyframes" type="checkbox" checked> <span style="color:#4d99ff">keyframes</span></label>
  <div class="hint">drag: orbit &middot; shift/right-drag: pan &middot; wheel: zoom &middot;
    click a camera: its image</div>
  <pre id="errors"></pre>
</div>
<div id="keyframe" class="box"><span id="keyframe_label"></span><img id="keyframe_image" alt="keyframe"></div>
<script>
window.onerror = function (message, source, line) {
  document.getElementById('errors').textContent += 'error: ' + message + ' (line ' + line + ')\n';
  document.body.dataset.status = 'error';
};
</script>
<script id="viewer_data" type="application/json">
@VIEWER_DATA@
</script>
<script>
'use strict';
const data = JSON.parse(document.getElementById('viewer_data').textContent);
const $ = (id) => document.getElementById(id);

function decode(base64, Type) {
  const text = atob(base64);
  const bytes = new Uint8Array(text.length);
  for (let i = 0; i < text.length; ++i) bytes[i] = text.charCodeAt(i);
  return new Type(bytes.buffer);
}

// 3-vectors and column-major 4x4 matrices.
const sub = (a, b) => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
const add = (a, b) => [a[0] + b[0], a[1] + b[1], a[2] + b[2]];
const scale = (a, s) => [a[0] * s, a[1] * s, a[2] * s];
const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
const normalize = (a) => scale(a, 1 / Math.hypot(a[0], a[1], a[2]));
function multiply(a, b) {
  const out = new Float32Array(16);
  for (let c = 0; c < 4; ++c)
    for (let r = 0; r < 4; ++r) {
      let s = 0;
      for (let k = 0; k < 4; ++k) s += a[k * 4 + r] * b[c * 4 + k];
      out[c * 4 + r] = s;
    }
  return out;
}
function perspective(fovy, aspect, near, far) {
  const f = 1 / Math.tan(fovy / 2), m = new Float32Array(16);
  m[0] = f / aspect; m[5] = f; m[10] = (far + near) / (near - far); m[11] = -1; m[14] = 2 * far * near / (near - far);
  return m;
}
function look_at(eye, target, up) {
  const z = normalize(sub(eye, target)), x = normalize(cross(up, z)), y = cross(z, x);
  return new Float32Array([x[0], y[0], z[0], 0, x[1], y[1], z[1], 0, x[2], y[2], z[2], 0,
                           -dot(x, eye), -dot(y, eye), -dot(z, eye), 1]);
}
// Rotates v by the unit quaternion q = [x, y, z, w].
function rotate(q, v) {
  const u = [q[0], q[1], q[2]], w = q[3];
  const t = scale(cross(u, v), 2);
  return add(add(v, scale(t, w)), cross(u, t));
}

const points = data.points ? decode(data.points, Float32Array) : new Float32Array(0);
const colours = data.colours ? decode(data.colours, Uint8Array) : new Uint8Array(0);
const trajectory = data.trajectory ? decode(data.trajectory, Float32Array) : new Float32Array(0);
const ground_truth = data.ground_truth ? decode(data.ground_truth, Float32Array) : new Float32Array(0);
const frame_count = trajectory.length / 7;
const pose_of = (array, i) => ({ t: Array.from(array.slice(i * 7, i * 7 + 3)),
                                 q: Array.from(array.slice(i * 7 + 3, i * 7 + 7)) });

// The view frames the cloud (2nd to 98th percentile per axis, so that stray points do not shrink it) and the path.
function scene_bounds() {
  const lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
  const n = points.length / 3;
  if (n > 0) {
    const step = Math.max(1, Math.floor(n / 20000));
    for (let a = 0; a < 3; ++a) {
      const values = [];
      for (let i = 0; i < n; i += step) values.push(points[i * 3 + a]);
      values.sort((p, q) => p - q);
      lo[a] = values[Math.floor(0.02 * (values.length - 1))];
      hi[a] = values[Math.ceil(0.98 * (values.length - 1))];
    }
  }
  for (let i = 0; i < frame_count; ++i)
    for (let a = 0; a < 3; ++a) {
      lo[a] = Math.min(lo[a], trajectory[i * 7 + a]);
      hi[a] = Math.max(hi[a], trajectory[i * 7 + a]);
    }
  if (!isFinite(lo[0])) return { centre: [0, 0, 0], radius: 1 };
  return { centre: scale(add(lo, hi), 0.5), radius: Math.max(1e-6, 0.5 * Math.hypot(...sub(hi, lo))) };
}
const bounds = scene_bounds();
const up = [0, -1, 0], right0 = [1, 0, 0], forward0 = [0, 0, 1];
const fovy = 50 * Math.PI / 180;
const view = { target: bounds.centre, distance: 1.15 * bounds.radius / Math.sin(fovy / 2), yaw: 0, pitch: 0.45 };
function eye_position() {
  const c = Math.cos(view.pitch);
  const offset = add(add(scale(right0, c * Math.sin(view.yaw)), scale(forward0, -c * Math.cos(view.yaw))),
                     scale(up, Math.sin(view.pitch)));
  return add(view.target, scale(offset, view.distance));
}

const canvas = $('view');
const gl = canvas.getContext('webgl', { preserveDrawingBuffer: true, antialias: false });
if (!gl) throw new Error('WebGL is not available in this browser');
function compile(type, source) {
  const shader = gl.createShader(type);
  gl.shaderSource(shader, source);
  gl.compileShader(shader);
  if (!gl.getShaderParameter(shader, gl.COMPILE_STATUS)) throw new Error(gl.getShaderInfoLog(shader));
  return shader;
}
const program = gl.createProgram();
gl.attachShader(program, compile(gl.VERTEX_SHADER, `
  attribute vec3 position; attribute vec3 colour; uniform mat4 mvp; uniform float point_size; varying vec3 v_colour;
  void main() { gl_Position = mvp * vec4(position, 1.0); gl_PointSize = point_size; v_colour = colour; }`));
gl.attachShader(program, compile(gl.FRAGMENT_SHADER, `
  precision mediump float; varying vec3 v_colour; void main() { gl_FragColor = vec4(v_colour, 1.0); }`));
gl.linkProgram(program);
if (!gl.getProgramParameter(program, gl.LINK_STATUS)) throw new Error(gl.getProgramInfoLog(program));
const where = { position: gl.getAttribLocation(program, 'position'), colour: gl.getAttribLocation(program, 'colour'),
                mvp: gl.getUniformLocation(program, 'mvp'), point_size: gl.getUniformLocation(program, 'point_size') };

// A drawable: float32 positions and colours (uint8 normalised or float), drawn as points, a strip or line pairs.
function buffer_of(array) {
  const b = gl.createBuffer();
  gl.bindBuffer(gl.ARRAY_BUFFER, b);
  gl.bufferData(gl.ARRAY_BUFFER, array, gl.STATIC_DRAW);
  return b;
}
function make_drawable(positions, colour_array, mode) {
  return { positions: buffer_of(positions), colours: buffer_of(colour_array), bytes: colour_array instanceof Uint8Array,
           count: positions.length / 3, mode: mode };
}
function draw_drawable(d, count) {
  if (!d || d.count === 0) return;
  gl.bindBuffer(gl.ARRAY_BUFFER, d.positions);
  gl.vertexAttribPointer(where.position, 3, gl.FLOAT, false, 0, 0);
  gl.bindBuffer(gl.ARRAY_BUFFER, d.colours);
  gl.vertexAttribPointer(where.colour, 3, d.bytes ? gl.UNSIGNED_BYTE : gl.FLOAT, d.bytes, 0, 0);
  gl.drawArrays(d.mode, 0, count === undefined ? d.count : count);
}
function solid(n, rgb) {
  const c = new Float32Array(n * 3);
  for (let i = 0; i < n; ++i) c.set(rgb, i * 3);
  return c;
}

const cloud = make_drawable(points, colours, gl.POINTS);
const path_positions = new Float32Array(frame_count * 3);
for (let i = 0; i < frame_count; ++i) path_positions.set(trajectory.slice(i * 7, i * 7 + 3), i * 3);
const estimate_colour = [1.0, 0.6, 0.1], truth_colour = [0.2, 0.9, 0.3], keyframe_colour = [0.3, 0.6, 1.0];
const estimate_path = make_drawable(path_positions, solid(frame_count, estimate_colour), gl.LINE_STRIP);
const truth_path = make_drawable(ground_truth, solid(ground_truth.length / 3, truth_colour), gl.LINE_STRIP);

// Frustum lines of a camera→world pose: the centre to the image corners at depth `size`, and the image rectangle.
const frustum_size = 0.08 * bounds.radius;
const default_camera = data.keyframes.length ? data.keyframes[0].camera : [1, 1, 0.5, 0.5, 1, 1];
function frustum_lines(pose, camera) {
  const [fx, fy, cx, cy, w, h] = camera;
  const corner = (u, v) => add(pose.t, rotate(pose.q, scale([(u - cx) / fx, (v - cy) / fy, 1], frustum_size)));
  const c = [corner(-0.5, -0.5), corner(w - 0.5, -0.5), corner(w - 0.5, h - 0.5), corner(-0.5, h - 0.5)];
  const lines = [];
  for (let i = 0; i < 4; ++i) lines.push(pose.t, c[i], c[i], c[(i + 1) % 4]);
  return lines.flat();
}
const keyframe_poses = data.keyframes.map((k) => ({ t: k.pose.slice(0, 3), q: k.pose.slice(3, 7) }));
let selected = -1;
function keyframe_drawable() {
  const positions = [], cols = [];
  data.keyframes.forEach((k, i) => {
    const lines = frustum_lines(keyframe_poses[i], k.camera);
    positions.push(...lines);
    for (let v = 0; v < lines.length / 3; ++v) cols.push(...(i === selected ? [1, 1, 1] : keyframe_colour));
  });
  return make_drawable(new Float32Array(positions), new Float32Array(cols), gl.LINES);
}
let keyframes = keyframe_drawable();

$('title').textContent = data.title;
document.title = 'fslam viewer: ' + data.title;
$('counts').textContent = points.length / 3 + ' of ' + data.points_total + ' points shown, ' + frame_count +
    ' frames, ' + data.keyframes.length + ' keyframes' + (ground_truth.length ? ', ground truth (Sim(3)-aligned)' : '');
const frame_slider = $('frame');
frame_slider.max = Math.max(0, frame_count - 1);
frame_slider.value = frame_slider.max;

let mvp = null;
function draw() {
  const width = Math.max(1, Math.floor(canvas.clientWidth * window.devicePixelRatio));
  const height = Math.max(1, Math.floor(canvas.clientHeight * window.devicePixelRatio));
  if (canvas.width !== width || canvas.height !== height) { canvas.width = width; canvas.height = height; }
  gl.viewport(0, 0, width, height);
  gl.clearColor(0.118, 0.118, 0.141, 1);
  gl.clear(gl.COLOR_BUFFER_BIT | gl.DEPTH_BUFFER_BIT);
  gl.enable(gl.DEPTH_TEST);
  gl.useProgram(program);
  gl.enableVertexAttribArray(where.position);
  gl.enableVertexAttribArray(where.colour);
  mvp = multiply(perspective(fovy, width / height, view.distance * 1e-3, view.distance * 1e3),
                 look_at(eye_position(), view.target, up));
  gl.uniformMatrix4fv(where.mvp, false, mvp);
  gl.uniform1f(where.point_size, Number($('point_size').value) * window.devicePixelRatio);
  const frame = Number(frame_slider.value);
  if ($('show_cloud').checked) draw_drawable(cloud);
  if ($('show_trajectory').checked) draw_drawable(estimate_path, frame + 1);
  if ($('show_ground_truth').checked) draw_drawable(truth_path);
  if ($('show_keyframes').checked) draw_drawable(keyframes);
  if (frame_count > 0) {
    const lines = frustum_lines(pose_of(trajectory, frame), default_camera);
    const current = make_drawable(new Float32Array(lines), solid(lines.length / 3, [1, 0.2, 0.2]), gl.LINES);
    draw_drawable(current);
    gl.deleteBuffer(current.positions);
    gl.deleteBuffer(current.colours);
  }
  $('frame_label').textContent = frame_count ? (frame + 1) + ' / ' + frame_count : '-';
  document.body.dataset.status = 'rendered';
}
let pending = false;
function redraw() {
  if (pending) return;
  pending = true;
  requestAnimationFrame(() => { pending = false; draw(); });
}

// Orbit (drag), pan (shift- or right-drag), zoom (wheel); a click without motion picks the nearest keyframe centre.
let drag = null;
canvas.addEventListener('contextmenu', (e) => e.preventDefault());
canvas.addEventListener('mousedown', (e) => {
  drag = { x: e.clientX, y: e.clientY, moved: 0, pan: e.shiftKey || e.button === 2 };
});
window.addEventListener('mouseup', (e) => { if (drag && drag.moved < 3) pick(e.clientX, e.clientY); drag = null; });
window.addEventListener('mousemove', (e) => {
  if (!drag) return;
  const dx = e.clientX - drag.x, dy = e.clientY - drag.y;
  drag.x = e.clientX; drag.y = e.clientY; drag.moved += Math.abs(dx) + Math.abs(dy);
  if (drag.pan) {
    const eye = eye_position(), z = normalize(sub(eye, view.target)), x = normalize(cross(up, z)), y = cross(z, x);
    const k = view.distance * 2 * Math.tan(fovy / 2) / canvas.clientHeight;
    view.target = add(view.target, add(scale(x, -dx * k), scale(y, dy * k)));
  } else {
    view.yaw += dx * 0.008;
    view.pitch = Math.max(-1.55, Math.min(1.55, view.pitch + dy * 0.008));
  }
  redraw();
});
canvas.addEventListener('wheel', (e) => { e.preventDefault(); view.distance *= Math.exp(e.deltaY * 0.001); redraw(); },
                        { passive: false });
function pick(x, y) {
  const rect = canvas.getBoundingClientRect();
  let best = -1, best_distance = 20;
  keyframe_poses.forEach((p, i) => {
    const v = [p.t[0], p.t[1], p.t[2], 1], clip = [0, 0, 0, 0];
    for (let r = 0; r < 4; ++r) for (let k = 0; k < 4; ++k) clip[r] += mvp[k * 4 + r] * v[k];
    if (clip[3] <= 0) return;
    const sx = rect.left + (clip[0] / clip[3] + 1) / 2 * rect.width;
    const sy = rect.top + (1 - clip[1] / clip[3]) / 2 * rect.height;
    const d = Math.hypot(sx - x, sy - y);
    if (d < best_distance) { best = i; best_distance = d; }
  });
  if (best < 0) return;
  selected = best;
  keyframes = keyframe_drawable();
  const k = data.keyframes[best];
  $('keyframe').style.display = 'block';
  $('keyframe_label').textContent = 'keyframe ' + (best + 1) + ' / ' + data.keyframes.length + ', frame ' + k.frame;
  $('keyframe_image').src = k.image;
  redraw();
}
for (const id of ['point_size', 'frame', 'show_cloud', 'show_trajectory', 'show_ground_truth', 'show_keyframes'])
  $(id).addEventListener('input', redraw);
let timer = null;
$('play').addEventListener('click', () => {
  if (timer) { clearInterval(timer); timer = null; $('play').textContent = 'play'; return; }
  if (Number(frame_slider.value) >= frame_count - 1) frame_slider.value = 0;
  $('play').textContent = 'pause';
  timer = setInterval(() => {
    frame_slider.value = Number(frame_slider.value) + 1;
    if (Number(frame_slider.value) >= frame_count - 1) {
      clearInterval(timer);
      timer = null;
      $('play').textContent = 'play';
    }
    redraw();
  }, 33);
});
window.addEventListener('resize', redraw);
draw();  // at once, so that a screenshot taken after loading shows the scene
</script>
</body>
</html>
)VIEWER";

}  // namespace fslam::eval::detail
