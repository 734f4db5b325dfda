// mien studio's page. Every pixel comes from the server (`mien still`'s
// code); this script keeps the pose (a profile or viseme, an amount and the
// FAPs set by hand, as `mien still --profile P --amount A --set F=V` takes
// them), asks for a new frame as controls move, and drops stale requests:
// at most one render is in flight, and only the newest pose waits behind it.
'use strict';

const token = new URLSearchParams(location.search).get('token') || '';
const api = (path) => path + (path.includes('?') ? '&' : '?') + 'token=' + encodeURIComponent(token);
const $ = (id) => document.getElementById(id);
const el = (tag, attrs = {}, ...kids) => {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (k === 'text') e.textContent = v; else e.setAttribute(k, v);
  }
  for (const k of kids) e.append(k);
  return e;
};
const SVG = 'http://www.w3.org/2000/svg';
const svg = (tag, attrs = {}) => {
  const e = document.createElementNS(SVG, tag);
  for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, v);
  return e;
};

// What the test (and a curious user, in the console) can read.
const studio = window.mienStudio = {
  renders: 0,        // frames painted
  latencies: [],     // ms from the input event to its frame painted
  lastBlob: null,    // the PNG on screen
  errors: 0,
  stopped: false,    // a request found the server gone
  pose: null,
  savedPng: null,    // the PNG "Save PNG" last downloaded
  previewBase64() { return base64Of(studio.lastBlob); },
  idle() { return !inflight && !pending; }, // no frame asked for and not yet painted
  savedBase64() { return base64Of(studio.savedPng); },
};
async function base64Of(blob) {
  const b = new Uint8Array(await blob.arrayBuffer());
  let s = '';
  for (let i = 0; i < b.length; i += 0x8000) s += String.fromCharCode.apply(null, b.subarray(i, i + 0x8000));
  return btoa(s);
}

let info = null;
const pose = studio.pose = { profile: 'neutral', viseme: null, amount: 1, set: {} };
let mode = 'pose'; // or 'timeline': what the preview shows

// --- errors -------------------------------------------------------------
function showError(msg) {
  const e = $('error');
  if (msg) { e.textContent = msg; e.hidden = false; studio.errors++; } else { e.hidden = true; e.textContent = ''; }
}
// A request the server never answered (it was stopped, Ctrl-C): the page
// says so in words, not as the browser's "Failed to fetch".
const STOPPED = 'The studio has stopped: its server no longer answers. Start `mien studio` again and reload this page.';
async function call(url, options) {
  try {
    return await fetch(url, options);
  } catch (e) {
    studio.stopped = true;
    showError(STOPPED);
    throw new Error(STOPPED);
  }
}
async function failure(r) {
  try { const j = await r.json(); return j.error || JSON.stringify(j); } catch { return `${r.status} ${r.statusText}`; }
}
async function postJson(path, body) {
  const r = await call(api(path), { method: 'POST', headers: { 'Content-Type': 'application/json' }, body: JSON.stringify(body) });
  if (!r.ok) throw new Error(await failure(r));
  return r.json();
}

// --- the pose's FAP values, as the server resolves them -----------------
function baseFaps() {
  const list = pose.viseme ? info.visemes : info.profiles;
  const name = pose.viseme || pose.profile;
  const p = list.find((x) => x.name === name);
  return info.faps.map((f, i) => f.neutral + pose.amount * ((p ? p.faps[i] : f.neutral) - f.neutral));
}
function currentFaps() {
  const v = baseFaps();
  info.faps.forEach((f, i) => { if (f.name in pose.set) v[i] = pose.set[f.name]; });
  return v;
}
function poseBody() {
  const b = { amount: pose.amount, set: pose.set };
  if (pose.viseme) b.viseme = pose.viseme; else b.profile = pose.profile;
  return b;
}

// --- rendering: one request in flight, the newest pose waiting ----------
let inflight = false;
let pending = null; // { kind, arg, t }
let shownUrl = null;

function requestFrame(kind, arg) {
  const t = performance.now();
  pending = { kind, arg, t: pending ? Math.min(pending.t, t) : t };
  if (!inflight) pump();
}
async function pump() {
  if (!pending) return;
  const job = pending; pending = null; inflight = true;
  try {
    const r = job.kind === 'pose'
      ? await call(api('/api/still'), { method: 'POST', headers: { 'Content-Type': 'application/json' }, body: JSON.stringify(job.arg) })
      : await call(api(`/api/frame?i=${job.arg}`));
    if (!r.ok) { showError(await failure(r)); return; }
    const blob = await r.blob();
    const url = URL.createObjectURL(blob);
    const img = $('preview');
    img.src = url;
    await img.decode();
    if (shownUrl) URL.revokeObjectURL(shownUrl);
    shownUrl = url;
    studio.lastBlob = blob;
    const held = r.headers.get('x-mien-held');
    $('held').textContent = held && Number(held) < 1
      ? `this pose would fold the mesh: held to ${Math.round(Number(held) * 100)} % of its displacement` : '';
    const faps = r.headers.get('x-mien-faps');
    if (faps) showFapValues(faps.split(',').map(Number));
    await new Promise((ok) => requestAnimationFrame(() => ok()));
    studio.latencies.push(performance.now() - job.t);
    studio.renders++;
    if ($('error').dataset.kind !== 'timeline') showError(null);
  } catch (e) {
    showError(String(e.message || e));
  } finally {
    inflight = false;
    if (pending) pump();
  }
}
function renderPose() { mode = 'pose'; requestFrame('pose', poseBody()); }

// --- the bar: expressions, visemes, amount ------------------------------
function pressed() {
  for (const b of document.querySelectorAll('header nav button')) {
    const on = b.dataset.kind === 'viseme' ? pose.viseme === b.dataset.name : !pose.viseme && pose.profile === b.dataset.name;
    b.setAttribute('aria-pressed', String(on));
  }
}
function choose(kind, name) {
  if (kind === 'viseme') { pose.viseme = name; pose.profile = null; } else { pose.profile = name; pose.viseme = null; }
  pose.set = {};
  syncControls(); pressed(); renderPose();
}
function buildBar() {
  for (const p of info.profiles) {
    $('expressions').append(el('button', { type: 'button', 'data-kind': 'profile', 'data-name': p.name, title: p.description, text: p.name }));
  }
  for (const v of info.visemes) {
    $('visemes').append(el('button', { type: 'button', 'data-kind': 'viseme', 'data-name': v.name, title: v.description, text: v.name }));
  }
  for (const b of document.querySelectorAll('header nav button')) b.addEventListener('click', () => choose(b.dataset.kind, b.dataset.name));
  $('amount').addEventListener('input', () => {
    pose.amount = Number($('amount').value);
    $('amount-value').textContent = pose.amount.toFixed(2);
    syncControls(); renderPose();
  });
  pressed();
}

// --- sliders: components (right) and every FAP (left) --------------------
const GROUPS = [['brows', 'Brows'], ['eyelids', 'Eyelids'], ['lips', 'Lips'], ['jaw', 'Jaw and mouth']];
const fmt = (v) => (Math.round(v * 100) / 100).toFixed(2);
function slider(id, label, min, max, step, marks, onInput, neutral, tooltip) {
  const input = el('input', { type: 'range', id, min, max, step });
  const out = el('output', { for: id });
  const track = el('span', { class: 'track' }, input);
  const box = el('div', { class: 'slider' }, el('label', { for: id, text: label }), track, out);
  if (marks && marks.length) {
    const list = el('datalist', { id: id + '-marks' });
    for (const [name, v] of marks) list.append(el('option', { value: v, label: name }));
    box.append(list); input.setAttribute('list', id + '-marks');
    input.title = marks.map(([n, v]) => `${n} ${v}`).join(' · ');
  }
  if (neutral !== undefined) {
    // Where the picture is as it is: a tick under the track.
    const at = (neutral - min) / (max - min);
    const tick = el('span', { class: 'neutral', title: `neutral ${neutral}` });
    // Through the CSSOM: the page's CSP refuses style attributes.
    tick.style.setProperty('--at', String(at));
    track.append(tick);
    box.dataset.neutral = neutral;
  }
  if (tooltip) { box.title = tooltip; input.title = tooltip; }
  input.addEventListener('input', () => { out.textContent = fmt(Number(input.value)); onInput(Number(input.value)); });
  return box;
}
function buildSliders() {
  const right = $('right');
  right.append(el('p', { class: 'note', text: "Left and right are the subject's own: their left is on your right." }));
  for (const [key, title] of GROUPS) {
    const fs = el('fieldset', { id: `group-${key}` }, el('legend', { text: title }));
    info.components.forEach((c, i) => {
      if (c.group !== key) return;
      fs.append(slider(`c${i}`, c.label, c.min, c.max, c.step, c.marks, (v) => {
        for (const f of c.faps) pose.set[f] = v;
        syncControls(`c${i}`); renderPose();
      }, c.neutral, c.tooltip));
    });
    right.append(fs);
  }
  const list = $('fap-list');
  info.faps.forEach((f, i) => {
    const [lo, hi] = f.range || [f.neutral - 1.5, f.neutral + 1.5];
    const pad = (hi - lo) * 0.25;
    const [min, max] = [(lo - pad).toFixed(2), (hi + pad).toFixed(2)];
    list.append(slider(`f${i}`, `F${f.number} ${f.name} (${f.unit})`, min, max, 0.01, null, (v) => {
      pose.set[f.name] = v;
      syncControls(`f${i}`); renderPose();
    }, f.neutral, `FAP ${f.number}, ${f.name}: from ${min} to ${max}; ${f.neutral} leaves the picture as it is.`));
  });
}
// Puts every control at the pose's values (but the one being moved).
function syncControls(except) {
  const v = currentFaps();
  showFapValues(v, except);
  info.components.forEach((c, i) => {
    if (`c${i}` === except) return;
    const j = info.faps.findIndex((f) => f.name === c.faps[0]);
    const input = $(`c${i}`);
    input.value = v[j];
    input.closest('.slider').querySelector('output').textContent = fmt(v[j]);
  });
  $('amount').value = pose.amount;
  $('amount-value').textContent = pose.amount.toFixed(2);
}
function showFapValues(v, except) {
  info.faps.forEach((f, i) => {
    const input = $(`f${i}`);
    if (!input) return;
    if (`f${i}` !== except) input.value = v[i];
    input.closest('.slider').querySelector('output').textContent = fmt(v[i]);
    input.closest('.slider').classList.toggle('changed', Math.abs(v[i] - f.neutral) > 1e-6);
  });
}

// --- saving ---------------------------------------------------------------
function download(name, blob) {
  const a = el('a', { href: URL.createObjectURL(blob), download: name });
  document.body.append(a); a.click(); a.remove();
  setTimeout(() => URL.revokeObjectURL(a.href), 10000);
}
function status(id, msg, bad) { const s = $(id); s.textContent = msg; s.classList.toggle('bad', !!bad); }
// The pose as a file name, as the server names its exports:
// `smile+open_jaw0.4`, `laugh+amount0.5`.
function poseName() {
  let name = pose.viseme || pose.profile || 'pose';
  const short = (v) => String(Number(Number(v).toPrecision(6)));
  if (pose.amount !== 1) name += `+amount${short(pose.amount)}`;
  for (const k of Object.keys(pose.set).sort()) name += `+${k}${short(pose.set[k])}`;
  return name.replace(/[^A-Za-z0-9+\-_.]/g, '_').slice(0, 100);
}
// A profile saved into --save-profiles is one of the studio's at once: its
// button joins the expressions (the server knows it by name from now on).
async function addSavedProfile(name) {
  const r = await call(api('/api/info'));
  if (!r.ok) return;
  info.profiles = (await r.json()).profiles;
  const p = info.profiles.find((q) => q.name === name);
  if (!p || document.querySelector(`nav#expressions > button[data-name="${name}"]`)) return;
  const b = el('button', { type: 'button', 'data-kind': 'profile', 'data-name': name, title: p.description, text: name });
  b.addEventListener('click', () => choose('profile', name));
  $('expressions').append(b);
  pressed();
}
async function saveProfile(overwrite) {
  const name = $('profile-name').value.trim();
  try {
    const j = await postJson('/api/profile', { name, description: $('profile-description').value, pose: poseBody(), overwrite });
    if (!j.saved) download(`${name}.toml`, new Blob([j.toml], { type: 'application/toml' }));
    else await addSavedProfile(name);
    status('save-status', j.saved ? `saved ${j.saved}` : `downloaded ${name}.toml (put it in a profiles folder's expressions/)`);
  } catch (e) {
    const msg = String(e.message || e);
    if (!overwrite && msg.includes('a profile of that name exists') && confirm(`${msg}\n\nReplace it?`)) return saveProfile(true);
    status('save-status', msg, true);
  }
}
function buildSave() {
  // The preview is encoded for speed; the saved file is `mien still`'s own
  // bytes for the same pose (or frame), asked for anew.
  $('save-png').addEventListener('click', async () => {
    const name = `${mode === 'timeline' ? `frame-${$('scrub').value}` : poseName()}.png`;
    try {
      const r = mode === 'timeline'
        ? await call(api(`/api/frame?i=${$('scrub').value}&exact=1`))
        : await call(api('/api/still?exact=1'), { method: 'POST', headers: { 'Content-Type': 'application/json' }, body: JSON.stringify(poseBody()) });
      if (!r.ok) throw new Error(await failure(r));
      studio.savedPng = await r.blob();
      download(name, studio.savedPng);
      status('save-status', `downloaded ${name}`);
    } catch (e) { status('save-status', String(e.message || e), true); }
  });
  $('save-profile').addEventListener('click', () => saveProfile(false));
  if (info.save_profiles) $('save-profile').title = `also writes ${info.save_profiles}/expressions/NAME.toml`;
}

// --- the point editor ------------------------------------------------------
let points = null;           // [[x, y]] × 66, as the server last took them
const undo = [];
let selected = -1;
function drawOverlay() {
  const o = $('overlay');
  o.replaceChildren();
  o.setAttribute('viewBox', `0 0 ${info.width} ${info.height}`);
  const r = Math.max(info.width, info.height) / 140;
  const vs = points.vertices;
  let d = '';
  for (const [a, b, c] of points.triangles) {
    d += `M${vs[a][0]},${vs[a][1]}L${vs[b][0]},${vs[b][1]}L${vs[c][0]},${vs[c][1]}Z`;
  }
  o.append(svg('path', { class: 'mesh', d, 'stroke-width': r / 4 }));
  points.points.forEach(([x, y], i) => {
    const c = svg('circle', { cx: x, cy: y, r, 'stroke-width': r / 4, tabindex: 0, 'data-id': i + 1,
      class: (points.derived[i] ? 'derived' : '') + (i === selected ? ' selected' : '') });
    c.append(svg('title'));
    c.firstChild.textContent = `point ${i + 1}${points.derived[i] ? ' (derived)' : ''}`;
    c.addEventListener('pointerdown', (ev) => startDrag(ev, i, c));
    c.addEventListener('focus', () => { selected = i; mark(); });
    c.addEventListener('keydown', (ev) => nudge(ev, i));
    o.append(c);
  });
}
function mark() {
  for (const c of $('overlay').querySelectorAll('circle')) c.classList.toggle('selected', Number(c.dataset.id) - 1 === selected);
}
function toImage(ev) {
  const m = $('overlay').getScreenCTM().inverse();
  const p = new DOMPoint(ev.clientX, ev.clientY).matrixTransform(m);
  return [Math.round(p.x * 100) / 100, Math.round(p.y * 100) / 100];
}
function startDrag(ev, i, c) {
  ev.preventDefault();
  selected = i; mark();
  c.setPointerCapture(ev.pointerId);
  const before = points.points.map((p) => p.slice());
  const move = (e) => { const [x, y] = toImage(e); c.setAttribute('cx', x); c.setAttribute('cy', y); };
  const up = (e) => {
    c.removeEventListener('pointermove', move);
    c.removeEventListener('pointerup', up);
    const to = toImage(e);
    applyPoints((now) => { const next = now.map((p) => p.slice()); next[i] = to; return next; }, true);
  };
  c.addEventListener('pointermove', move);
  c.addEventListener('pointerup', up);
}
function nudge(ev, i) {
  const step = ev.shiftKey ? 10 : 1;
  const d = { ArrowLeft: [-step, 0], ArrowRight: [step, 0], ArrowUp: [0, -step], ArrowDown: [0, step] }[ev.key];
  if (!d) return;
  ev.preventDefault();
  applyPoints((now) => {
    const next = now.map((p) => p.slice());
    next[i] = [next[i][0] + d[0], next[i][1] + d[1]];
    return next;
  }, true);
}
// Point edits go to the server one at a time, each from the points the
// one before it left (a burst of arrow keys adds up).
let pointsQueue = Promise.resolve();
function applyPoints(makeNext, keepUndo, save = false) {
  pointsQueue = pointsQueue.then(() => applyPointsNow(makeNext, keepUndo, save));
  return pointsQueue;
}
async function applyPointsNow(makeNext, keepUndo, save) {
  const before = points.points.map((p) => p.slice());
  const next = makeNext(before);
  try {
    const j = await postJson('/api/points', { points: next, save });
    if (keepUndo) { undo.push(before); $('undo-points').disabled = false; }
    points = j.points;
    status('points-status', j.saved ? `saved ${j.saved}` : save ? 'downloaded points.json' : 'points taken');
    if (save && !j.saved) download('points.json', new Blob([points.json], { type: 'application/json' }));
    redraw();
    if (mode === 'pose') renderPose();
  } catch (e) {
    status('points-status', String(e.message || e), true);
    redraw(); // back to the points the server holds
  }
}
// Redraws the overlay, keeping the keyboard on the point it was on.
function redraw() {
  const refocus = document.activeElement && document.activeElement.tagName === 'circle';
  drawOverlay();
  const focus = $('overlay').querySelector(`circle[data-id="${selected + 1}"]`);
  if (refocus && focus) focus.focus();
}
// The overlay is an <svg>, which has no `hidden` property: the attribute
// (hidden by studio.css) is what shows or hides it.
function showOverlay(on) {
  $('overlay').toggleAttribute('hidden', !on);
  if (on) drawOverlay();
}
function buildPoints() {
  points = info.points;
  $('show-points').addEventListener('change', () => showOverlay($('point-editor').open && $('show-points').checked));

  $('undo-points').addEventListener('click', () => {
    const prev = undo.pop();
    $('undo-points').disabled = undo.length === 0;
    if (prev) applyPoints(() => prev, false);
  });
  $('save-points').addEventListener('click', () => applyPoints((now) => now, false, true));
  if (info.save_landmarks) $('save-points').title = `also writes ${info.save_landmarks}`;
  // The overlay shows while the Points panel is open (and "show" is on).
  $('point-editor').addEventListener('toggle', () => {
    if ($('point-editor').open && !$('show-points').checked) $('show-points').checked = true;
    showOverlay($('point-editor').open && $('show-points').checked);
  });
}

// --- timeline mode ----------------------------------------------------------
let track = null; // what /api/timeline said
let playing = false;
function drawTrack() {
  const t = $('track');
  t.replaceChildren();
  if (!track || track.error) return;
  const w = t.clientWidth || 600, h = 44;
  t.setAttribute('viewBox', `0 0 ${w} ${h}`);
  const x = (s) => (s / track.duration) * w;
  for (const v of track.visemes) {
    const r = svg('rect', { class: 'viseme', x: x(v.at), y: 24, width: Math.max(1, x(Math.min(v.end, track.duration)) - x(v.at)), height: 16 });
    r.append(svg('title')); r.firstChild.textContent = `${v.label} ${v.at.toFixed(2)}–${v.end.toFixed(2)} s`;
    t.append(r);
  }
  for (const k of track.keys) {
    t.append(svg('rect', { class: 'key', x: x(k.at) - 1.5, y: 2, width: 3, height: 20 }));
    const label = svg('text', { x: x(k.at) + 4, y: 13 }); label.textContent = k.label; t.append(label);
  }
  const f = Number($('scrub').value);
  const cx = x(f / track.fps);
  t.append(svg('line', { class: 'cursor', x1: cx, x2: cx, y1: 0, y2: h }));
}
function showFrame(i) {
  $('scrub').value = i;
  $('time').textContent = `${(i / track.fps).toFixed(2)} s`;
  drawTrack();
  mode = 'timeline';
  requestFrame('frame', i);
}
async function pollTimeline(first) {
  try {
    const r = await call(api('/api/timeline'));
    const j = await r.json();
    if (!track || j.version !== track.version) {
      track = j;
      if (j.error) {
        $('error').dataset.kind = 'timeline';
        showError(`timeline: ${j.error}`);
        drawTrack();
      } else {
        if ($('error').dataset.kind === 'timeline') { delete $('error').dataset.kind; showError(null); }
        $('scrub').max = j.frames - 1;
        if (Number($('scrub').value) > j.frames - 1) $('scrub').value = j.frames - 1;
        if (!first || mode === 'timeline') showFrame(Number($('scrub').value)); else drawTrack();
      }
    }
  } catch (e) { /* the server is gone or busy: try again */ }
  setTimeout(pollTimeline, 700);
}
function play() {
  playing = !playing;
  $('play').textContent = playing ? 'Pause' : 'Play';
  if (!playing || !track || track.error) { playing = false; $('play').textContent = 'Play'; return; }
  const start = performance.now() - (Number($('scrub').value) / track.fps) * 1000;
  const tick = () => {
    if (!playing || !track || track.error) return;
    const i = Math.floor(((performance.now() - start) / 1000) * track.fps) % track.frames;
    if (i !== Number($('scrub').value) || mode !== 'timeline') showFrame(i);
    requestAnimationFrame(tick);
  };
  requestAnimationFrame(tick);
}
function buildTimeline() {
  if (!info.timeline) return;
  $('timeline').hidden = false;
  document.body.classList.add('has-timeline');
  $('play').addEventListener('click', play);
  $('scrub').addEventListener('input', () => showFrame(Number($('scrub').value)));
  pollTimeline(true);
}

// --- export -------------------------------------------------------------------
function buildExport() {
  const src = $('export-source');
  if (info.timeline) src.append(el('option', { value: 'timeline', text: 'the timeline' }));
  src.append(el('option', { value: 'pose', text: 'a loop into this expression' }));
  const fmt = $('export-format');
  for (const f of ['gif', 'apng', 'webp', 'webm']) fmt.append(el('option', { value: f, text: f.toUpperCase() }));
  for (const p of info.presets) fmt.append(el('option', { value: `preset:${p}`, text: `${p} sticker` }));
  $('export-go').addEventListener('click', async () => {
    const f = fmt.value;
    const body = f.startsWith('preset:') ? { preset: f.slice(7) } : { format: f };
    if (body.preset && $('export-fit').value) body.fit_duration = $('export-fit').value;
    if (src.value === 'pose') body.pose = poseBody();
    const bar = $('export-progress');
    try {
      $('export-go').disabled = true;
      const job = await postJson('/api/export', body);
      bar.hidden = false; bar.max = Math.max(1, job.total); bar.value = 0;
      status('export-status', 'rendering…');
      for (;;) {
        await new Promise((ok) => setTimeout(ok, 150));
        const s = await (await call(api('/api/export'))).json();
        if (s.id !== job.id) throw new Error('another export took its place');
        bar.value = s.frames;
        if (!s.done) continue;
        if (s.error) throw new Error(s.error);
        status('export-status', `${s.line} — downloading ${s.name}`);
        const a = el('a', { href: api('/api/export/file'), download: s.name });
        document.body.append(a); a.click(); a.remove();
        break;
      }
    } catch (e) {
      status('export-status', String(e.message || e), true);
    } finally {
      $('export-go').disabled = false;
      bar.hidden = true;
    }
  });
}

// --- start ----------------------------------------------------------------------
async function start() {
  try {
    const r = await call(api('/api/info'));
    if (!r.ok) throw new Error(await failure(r));
    info = await r.json();
  } catch (e) { showError(`cannot reach the studio: ${e.message || e}`); return; }
  $('preview').width = info.width; $('preview').height = info.height;
  buildBar(); buildSliders(); buildSave(); buildPoints(); buildTimeline(); buildExport();
  syncControls();
  renderPose();
}
start();
