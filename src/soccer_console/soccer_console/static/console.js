// soccer console page: draws the state the console streams over /ws on a canvas, to scale.
// window.consoleView holds what was drawn last (positions in field metres and canvas pixels),
// for tests and for anyone debugging the page.
'use strict';

const PATH_COLOURS = ['#50c8ff', '#ffa03c', '#96ff78'];
const $ = (id) => document.getElementById(id);
const field = $('field');
let ctx = field.getContext('2d', {alpha: false});   // opaque: cheaper to composite
const view = window.consoleView = {
  geometry: null, transform: null, state: null, drawn: null, framesDrawn: 0,
  fps: 0, imageDelays: [], allDelays: [], images: 0, imagesByKind: {}, potential: null, connected: false, drawMs: 0,
};
let ws = null;
let pending = null;        // newest state not drawn yet
let frameTimes = [];
let background = null;     // the field, drawn once per layout
let panelAt = 0;           // the side panel is text: a few updates a second are plenty
const PANEL_PERIOD_MS = 200;
const shown = {};          // the side panel's last contents, to write only what changed

// --- connection --------------------------------------------------------------------------
function connect() {
  ws = new WebSocket(`ws://${location.host}/ws`);
  ws.binaryType = 'arraybuffer';
  ws.onopen = () => { view.connected = true; $('conn').textContent = 'live'; $('conn').className = 'ok';
                      sendStreams(); };
  ws.onclose = () => { view.connected = false; $('conn').textContent = 'disconnected: retrying';
                       $('conn').className = ''; setTimeout(connect, 1000); };
  ws.onmessage = (ev) => {
    if (typeof ev.data === 'string') {
      const m = JSON.parse(ev.data);
      if (m.type === 'state') { pending = m; schedule(); }
      else if (m.type === 'geometry') { view.geometry = m; layout(); }
      else if (m.type === 'potential') view.potential = m;
    } else {
      onImage(ev.data);
    }
  };
}

function send(obj) { if (ws && ws.readyState === 1) ws.send(JSON.stringify(obj)); }

function sendStreams() {
  send({op: 'streams', camera: $('s-camera').checked, debug: $('s-debug').checked,
        potential: $('s-potential').checked});
  $('debug-fig').hidden = !$('s-debug').checked;
  if (!$('s-potential').checked) view.potential = null;
}

// --- images: [4-byte length][JSON header][JPEG] ------------------------------------------
function onImage(buf) {
  const n = new DataView(buf).getUint32(0);
  const head = JSON.parse(new TextDecoder().decode(new Uint8Array(buf, 4, n)));
  const blob = new Blob([new Uint8Array(buf, 4 + n)], {type: 'image/jpeg'});
  createImageBitmap(blob).then((bmp) => {
    const c = $(head.kind);
    if (!c) return;
    if (c.width !== bmp.width || c.height !== bmp.height) { c.width = bmp.width; c.height = bmp.height; }
    c.getContext('2d').drawImage(bmp, 0, 0);
    bmp.close();
    view.imagesByKind[head.kind] = (view.imagesByKind[head.kind] || 0) + 1;
    if (head.kind === 'camera') {
      const delay = Date.now() - head.received * 1000;   // console received it -> drawn here
      view.imageDelays.push(delay);
      view.allDelays.push(delay);
      if (view.allDelays.length > 10000) view.allDelays.shift();
      view.images += 1;
    }
  });
}

// --- drawing -----------------------------------------------------------------------------
function layout() {
  const g = view.geometry;
  const spanX = g.length + 2 * g.goal_depth + 0.12, spanY = g.width + 0.12;
  const s = Math.min(field.width / spanX, field.height / spanY);
  view.transform = {scale: s, ox: field.width / 2, oy: field.height / 2};
  background = null;
}

function px(x, y) {
  const t = view.transform;
  return [t.ox + x * t.scale, t.oy - y * t.scale];
}

function toField(cx, cy) {
  const t = view.transform;
  return [(cx - t.ox) / t.scale, (t.oy - cy) / t.scale];
}

function circle(x, y, r, fill, stroke) {
  const [cx, cy] = px(x, y);
  ctx.beginPath();
  ctx.arc(cx, cy, r * view.transform.scale, 0, 2 * Math.PI);
  if (fill) { ctx.fillStyle = fill; ctx.fill(); }
  if (stroke) { ctx.strokeStyle = stroke; ctx.stroke(); }
}

function heading(x, y, th, len, colour) {
  const [a, b] = px(x, y), [c, d] = px(x + len * Math.cos(th), y + len * Math.sin(th));
  ctx.beginPath(); ctx.moveTo(a, b); ctx.lineTo(c, d);
  ctx.strokeStyle = colour; ctx.lineWidth = 2; ctx.stroke(); ctx.lineWidth = 1;
}

// Text kept inside the canvas.
function label(text, cx, cy, colour) {
  ctx.font = '12px sans-serif';
  const w = ctx.measureText(text).width;
  const x = Math.max(2, Math.min(field.width - w - 2, cx));
  const y = Math.max(12, Math.min(field.height - 3, cy));
  ctx.fillStyle = 'rgba(0,0,0,0.55)'; ctx.fillRect(x - 2, y - 11, w + 4, 14);
  ctx.fillStyle = colour; ctx.fillText(text, x, y);
}

function drawField(g) {
  if (!background) {
    background = document.createElement('canvas');
    background.width = field.width; background.height = field.height;
    const keep = ctx;
    ctx = background.getContext('2d');
    drawFieldOnce(g);
    ctx = keep;
  }
  ctx.drawImage(background, 0, 0);
}

function drawFieldOnce(g) {
  const hl = g.length / 2, hw = g.width / 2, gw = g.goal_width / 2, gd = g.goal_depth;
  ctx.fillStyle = '#111'; ctx.fillRect(0, 0, field.width, field.height);
  const [x0, y0] = px(-hl, hw), [x1, y1] = px(hl, -hw);
  ctx.fillStyle = '#1d5e2a'; ctx.fillRect(x0, y0, x1 - x0, y1 - y0);
  ctx.strokeStyle = '#e8e8e8'; ctx.lineWidth = 2; ctx.strokeRect(x0, y0, x1 - x0, y1 - y0);
  for (const [s, colour] of [[-1, '#2c6bff'], [1, '#f3d21a']]) {   // ours at -x, theirs at +x
    const [a, b] = px(s > 0 ? hl : -hl - gd, gw), [c, d] = px(s > 0 ? hl + gd : -hl, -gw);
    ctx.fillStyle = colour + '55'; ctx.fillRect(a, b, c - a, d - b);
    ctx.strokeRect(a, b, c - a, d - b);
  }
  const [m0, m1] = px(0, hw), [m2, m3] = px(0, -hw);
  ctx.beginPath(); ctx.moveTo(m0, m1); ctx.lineTo(m2, m3); ctx.stroke();
  circle(0, 0, 0.2, null, '#e8e8e8');
  ctx.lineWidth = 1;
  for (const [sx, sy] of g.free_ball_spots) circle(sx, sy, 0.008, '#e8e8e8', null);
}

function drawPotential(g, p) {
  const cw = g.length / p.width, ch = g.width / p.height;   // cells span the field
  for (let j = 0; j < p.height; j++) {
    for (let i = 0; i < p.width; i++) {
      const v = p.data[j * p.width + i];
      if (v <= 0) continue;
      const [a, b] = px(-g.length / 2 + i * cw, -g.width / 2 + (j + 1) * ch);
      const hue = 240 - 2.4 * Math.min(100, v);
      ctx.fillStyle = `hsla(${hue},90%,50%,0.3)`;
      ctx.fillRect(a, b, cw * view.transform.scale + 0.5, ch * view.transform.scale + 0.5);
    }
  }
}

function draw(st) {
  const g = view.geometry;
  if (!g || !view.transform) return;
  drawField(g);
  if (view.potential) drawPotential(g, view.potential);
  const drawn = {stamp_ns: st.stamp_ns, vision_stamp_ns: st.vision_stamp_ns, time: st.time, home: [], opponents: [], ball: null, truth: null};
  // Ground truth first, faint, so vision's errors show against it.
  if (st.truth && $('s-truth').checked) {
    for (const [x, y, th] of st.truth.home) {
      circle(x, y, g.robot_radius, null, 'rgba(255,255,255,0.55)');
      heading(x, y, th, g.robot_radius, 'rgba(255,255,255,0.4)');
    }
    for (const [x, y] of st.truth.opponents) circle(x, y, g.robot_radius, null, 'rgba(255,255,255,0.35)');
    if (st.truth.ball) circle(st.truth.ball[0], st.truth.ball[1], g.ball_radius * 1.6, null, 'rgba(255,255,255,0.7)');
    drawn.truth = st.truth;
  }
  for (const [id, pts] of Object.entries(st.paths)) {
    if (pts.length < 2) continue;
    ctx.beginPath();
    pts.forEach(([x, y], k) => { const [a, b] = px(x, y); if (k) ctx.lineTo(a, b); else ctx.moveTo(a, b); });
    ctx.strokeStyle = PATH_COLOURS[id % 3]; ctx.lineWidth = 2; ctx.stroke(); ctx.lineWidth = 1;
  }
  for (const [id, goal] of Object.entries(st.goals)) {
    if (!goal) continue;
    const [a, b] = px(goal[0], goal[1]);
    ctx.strokeStyle = PATH_COLOURS[id % 3]; ctx.lineWidth = 3;
    ctx.beginPath(); ctx.moveTo(a - 6, b - 6); ctx.lineTo(a + 6, b + 6);
    ctx.moveTo(a + 6, b - 6); ctx.lineTo(a - 6, b + 6); ctx.stroke(); ctx.lineWidth = 1;
  }
  st.trail.forEach(([x, y], k) => circle(x, y, g.ball_radius * 0.5,
                                         `rgba(255,106,26,${0.1 + 0.5 * k / st.trail.length})`, null));
  for (const [x, y, th] of st.opponents) {
    circle(x, y, g.cover_radius, '#f3d21a', '#222');
    if (th !== null) heading(x, y, th, g.robot_radius, '#222');
    const [cx, cy] = px(x, y);
    drawn.opponents.push({x, y, px: cx, py: cy});
  }
  const info = {};
  for (const r of st.robots) info[r.id] = r;
  for (const r of st.home) {
    if (!r.seen) continue;
    circle(r.x, r.y, g.cover_radius, '#2c6bff', '#cfe');
    heading(r.x, r.y, r.th, g.robot_radius, '#fff');
    const [cx, cy] = px(r.x, r.y);
    const i = info[r.id] || {};
    label(`${r.id} ${i.label || ''} ${i.role || ''}`.trim(), cx + 14, cy - 6, '#cde');
    if (i.behaviour) label(i.behaviour, cx + 14, cy + 9, '#9ab');
    drawn.home.push({id: r.id, x: r.x, y: r.y, th: r.th, px: cx, py: cy});
  }
  if (st.ball) {
    circle(st.ball[0], st.ball[1], g.ball_radius, '#ff6a1a', '#000');
    const [cx, cy] = px(st.ball[0], st.ball[1]);
    drawn.ball = {x: st.ball[0], y: st.ball[1], px: cx, py: cy};
  }
  if (st.stop) label('STOPPED', field.width / 2 - 30, 20, '#f66');
  else if (st.paused) label('PAUSED', field.width / 2 - 26, 20, '#fd6');
  view.drawn = drawn;
  view.state = st;
  view.framesDrawn += 1;
  const now = performance.now();
  frameTimes.push(now);
  if (now - panelAt >= PANEL_PERIOD_MS) { panelAt = now; panel(st); }
}

// --- the side panel ----------------------------------------------------------------------
function fmt(v, d = 0, unit = '') { return v === null || v === undefined ? '-' : `${Number(v).toFixed(d)}${unit}`; }

function put(id, prop, value) {
  const key = id + '.' + prop;
  if (shown[key] === value) return;
  shown[key] = value;
  $(id)[prop] = value;
}

function panel(st) {
  put('score', 'textContent', st.score ? `${st.score[0]}:${st.score[1]}` : '-:-');
  put('time', 'textContent', st.time === null ? 't -' : `t ${st.time.toFixed(1)} s`);
  put('stop', 'textContent', st.stop ? 'RELEASE' : 'STOP');
  put('stop', 'className', st.stop ? 'stop on' : 'stop');
  for (const id of ['pause', 'reset', 'place']) put(id, 'disabled', !st.sim);
  put('pause', 'textContent', st.paused ? 'resume' : 'pause');
  put('robot-rows', 'innerHTML', st.robots.map((r) =>
    `<tr><td>${r.id}</td><td>${r.label}</td><td>${r.role}</td><td>${r.behaviour}</td>` +
    `<td>${r.command ? r.command.join(',') : '-'}</td><td>${fmt(r.command_age === null ? null : r.command_age * 1000, 0, ' ms')}</td>` +
    `<td>${fmt(r.air_age_ms, 0, ' ms')}</td></tr>`).join(''));
  const rf = st.rf;
  put('link', 'textContent', `RF link use ${fmt(rf.link_use === null ? null : rf.link_use * 100, 0, ' %')}, ` +
    `longest refresh ${fmt(rf.refresh_max_ms, 0, ' ms')}, connected ${rf.connected || '-'}`);
  put('nodes', 'innerHTML', st.nodes.map((n) =>
    `<li class="${n.level || ''}" title="${n.message}">${n.topic} ${n.level || ''} ` +
    `${n.age === null ? '' : fmt(n.age, 1, ' s ago')} ${n.message}</li>`).join(''));
  put('events', 'innerHTML', st.events.slice().reverse().map((e) => e.kind === 'goal'
    ? `<li>goal ${e.team} at ${fmt(e.time, 1, ' s')}</li>`
    : `<li>free ball at ${fmt(e.time, 1, ' s')}: (${e.from}) to (${e.to})</li>`).join(''));
}

// --- controls ----------------------------------------------------------------------------
function toggleStop() { send({op: 'stop', value: !(view.state && view.state.stop)}); }
$('stop').onclick = toggleStop;
document.addEventListener('keydown', (ev) => {
  if (ev.code === 'Space' && ev.target.tagName !== 'INPUT') { ev.preventDefault(); toggleStop(); }
});
$('pause').onclick = () => send({op: 'pause', value: !(view.state && view.state.paused)});
$('reset').onclick = () => send({op: 'reset'});
field.addEventListener('click', (ev) => {
  if (!$('place').checked || !view.transform) return;
  const r = field.getBoundingClientRect();
  const [x, y] = toField((ev.clientX - r.left) * field.width / r.width,
                         (ev.clientY - r.top) * field.height / r.height);
  send({op: 'place_ball', x, y});
});
for (const id of ['s-camera', 's-debug', 's-potential']) $(id).onchange = sendStreams;

// --- the draw loop and the page's own figures --------------------------------------------
// A frame is asked for only when a new state came (no idle 60 Hz animation loop).
let scheduled = false;
function schedule() { if (!scheduled) { scheduled = true; requestAnimationFrame(tick); } }
function tick() {
  scheduled = false;
  if (pending) {
    const st = pending; pending = null;
    const t0 = performance.now();
    draw(st);
    view.drawMs += performance.now() - t0;   // the page's own cost, for anyone tuning it
  }
}

setInterval(() => {
  const now = performance.now();
  frameTimes = frameTimes.filter((t) => now - t <= 1000);
  view.fps = frameTimes.length;
  const d = view.imageDelays.splice(0).sort((a, b) => a - b);
  const med = d.length ? d[Math.floor(d.length / 2)] : null;
  $('fps').textContent = `${view.fps} frames/s`;
  if (med !== null) $('camera-delay').textContent = `${med.toFixed(0)} ms`;
  send({op: 'stats', fps: view.fps, frames: view.framesDrawn, images: view.images,
        image_delay_ms_median: med, image_delay_ms_max: d.length ? d[d.length - 1] : null});
}, 1000);

connect();
