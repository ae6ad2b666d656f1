// The tune page's keys (docs/tune.md, "Keys"): which blend values are keyed, the Key buttons, and
// the strip that plots each keyed value over the shot with its keys draggable in frame and value.
// The keys live in values.keys (the server's form, app/tune/tune_keys.h); the server evaluates
// them at the frame (the values in each /api/check answer) and samples their curves.
'use strict';

let curves = [];  // /api/check's "curves": [{path, frames, values}]
const keyPath = (m, name) => `blends[${m}].${name}`;
const keyable = (k) => k.kind === 'depth' || k.kind === 'log' || k.kind === 'linear';

function keyEntry(m, name) { return values.keys.find((e) => e.path === keyPath(m, name)); }

// "Key": sets a key at the current frame to the control's value, or removes the one there (the
// value is no longer keyed once its last key goes).
function toggleKey(m, name) {
  const f = values.frame, v = values.blends[m][name], e = keyEntry(m, name);
  if (!e) {
    values.keys.push({path: keyPath(m, name), owner: 'blend', index: m, name, interp: 'linear',
                      keys: [[f, v]]});
  } else {
    const i = e.keys.findIndex(([kf]) => kf === f);
    if (i >= 0) e.keys.splice(i, 1);
    else { e.keys.push([f, v]); e.keys.sort((a, b) => a[0] - b[0]); }
    if (!e.keys.length) values.keys.splice(values.keys.indexOf(e), 1);
  }
  keysChanged();
}

// A keyed control edited at a frame: its key there takes the value (a key is added when there
// is none), as an animator expects.
function setKeyHere(m, name, v) {
  const e = keyEntry(m, name);
  if (!e || typeof v !== 'number') return false;
  const i = e.keys.findIndex(([kf]) => kf === values.frame);
  if (i >= 0) e.keys[i][1] = v;
  else { e.keys.push([values.frame, v]); e.keys.sort((a, b) => a[0] - b[0]); }
  return true;
}

// A key moved (the strip's drag): its frame kept strictly between its neighbours' (keys are
// strictly increasing whole frames, docs/shot-file.md).
function moveKey(path, i, frame, value) {
  const e = values.keys.find((x) => x.path === path);
  if (!e || !e.keys[i]) return;
  const lo = i > 0 ? e.keys[i - 1][0] + 1 : -1e8, hi = i + 1 < e.keys.length ? e.keys[i + 1][0] - 1 : 1e8;
  e.keys[i] = [Math.min(hi, Math.max(lo, Math.round(frame))), +(+value).toPrecision(6)];
  keysChanged();
}

function keysChanged() {
  if (stash) { stash = null; showAB(); }
  showKeys();
  drawStrip();
  update();
}

// The answer's values at the frame: a keyed control shows its keys' value there.
function takeKeyedValues(check) {
  if (check.curves) curves = check.curves;
  if (!check.blends || !check.blends.length) return;
  for (const e of values.keys) {
    if (e.owner !== 'blend' || !check.blends[e.index]) continue;
    values.blends[e.index][e.name] = check.blends[e.index][e.name];
    const el = $(`b${e.index}-${e.name}`), k = KEYS.find((x) => x.key === e.name);
    if (el && el !== document.activeElement) {
      el.value = values.blends[e.index][e.name];
      $(`b${e.index}-${e.name}-slider`).value = toSlider(k, values.blends[e.index][e.name]);
    }
  }
  showKeys();
  drawStrip();
}

// Each control: whether it is keyed, and the keys around the current frame.
function showKeys() {
  values.blends.forEach((b, m) => {
    for (const k of KEYS.filter(keyable)) {
      const e = keyEntry(m, k.key), info = $(`b${m}-${k.key}-keys`);
      if (!info) continue;  // before the controls are built
      const row = info.parentElement;
      const f = values.frame;
      row.classList.toggle('keyed', !!e);
      $(`b${m}-${k.key}-key`).classList.toggle('here', !!e && e.keys.some(([kf]) => kf === f));
      if (!e) { info.textContent = ''; continue; }
      const before = e.keys.filter(([kf]) => kf < f).pop(), at = e.keys.find(([kf]) => kf === f);
      const after = e.keys.find(([kf]) => kf > f);
      const key = (x) => `${x[0]}: ${fmt(x[1], 4)}`;
      info.textContent = `keyed (${e.interp}, ${e.keys.length}): ` +
          [before ? '\u25c2 ' + key(before) : '', at ? 'key here' : '', after ? key(after) + ' \u25b8' : '']
              .filter((s) => s).join('  ');
    }
  });
}

// ---- the strip: each keyed value over the shot -------------------------------------------
const S = {x0: 8, w: 384, lane: 56, gap: 14};
function stripEntries() {
  return values.keys.concat((state.keys || []).filter((e) => e.owner === 'rig'));
}
function stripFrames() {
  let lo = state.frames[0], hi = state.frames[state.frames.length - 1];
  for (const e of stripEntries()) for (const [f] of e.keys) { lo = Math.min(lo, f); hi = Math.max(hi, f); }
  return [lo, Math.max(hi, lo + 1)];
}
function laneScale(e) {
  const c = curves.find((x) => x.path === e.path);
  const vs = e.keys.map((k) => k[1]).concat(c ? c.values : []);
  let lo = Math.min(...vs), hi = Math.max(...vs);
  if (hi - lo < 1e-9) { lo -= 1; hi += 1; }
  const pad = 0.12 * (hi - lo);
  return [lo - pad, hi + pad];
}
let stripScales = null;  // the lanes' scales, held while a key is dragged
function stripGeometry(e, lane) {
  const [f0, f1] = stripFrames();
  const [v0, v1] = (stripScales && stripScales[e.path]) || laneScale(e);
  const top = lane * (S.lane + S.gap) + S.gap;
  return {
    x: (f) => S.x0 + (f - f0) / (f1 - f0) * S.w,
    y: (v) => top + S.lane - (v - v0) / (v1 - v0) * S.lane,
    frame: (x) => f0 + (x - S.x0) / S.w * (f1 - f0),
    value: (y) => v0 + (top + S.lane - y) / S.lane * (v1 - v0),
    top,
  };
}
function drawStrip() {
  const c = $('strip');
  const entries = stripEntries();
  $('stripbox').hidden = !entries.length;
  c.height = Math.max(1, entries.length * (S.lane + S.gap) + S.gap);
  c.style.height = c.height + 'px';
  const ctx = c.getContext('2d');
  ctx.clearRect(0, 0, c.width, c.height);
  ctx.font = '11px sans-serif';
  entries.forEach((e, lane) => {
    const g = stripGeometry(e, lane), rig = e.owner === 'rig';
    ctx.fillStyle = '#181a1e';
    ctx.fillRect(S.x0, g.top, S.w, S.lane);
    ctx.fillStyle = '#888';
    ctx.fillText(`${e.path} (${e.interp})${rig ? ', the file\'s' : ''}`, S.x0, g.top - 3);
    const cur = curves.find((x) => x.path === e.path);
    ctx.strokeStyle = rig ? '#ffb46c' : '#6cb4ff';
    ctx.beginPath();
    const pts = cur ? cur.frames.map((f, i) => [f, cur.values[i]]) : e.keys;
    pts.forEach(([f, v], i) => (i ? ctx.lineTo : ctx.moveTo).call(ctx, g.x(f), g.y(v)));
    ctx.stroke();
    for (const [f, v] of e.keys) {
      ctx.fillStyle = rig ? '#ffb46c' : (f === values.frame ? '#ffd36c' : '#dde1e6');
      ctx.fillRect(g.x(f) - 3.5, g.y(v) - 3.5, 7, 7);
    }
    ctx.fillStyle = 'rgba(255,211,108,0.6)';
    ctx.fillRect(g.x(values.frame) - 0.5, g.top, 1, S.lane);
  });
}
// Where key i of `path` is drawn, in CSS pixels from the strip's top left (the tests drag it).
function stripDot(path, i) {
  const entries = stripEntries(), lane = entries.findIndex((e) => e.path === path);
  const c = $('strip'), g = stripGeometry(entries[lane], lane), k = entries[lane].keys[i];
  const sx = c.clientWidth / c.width, sy = c.clientHeight / c.height;
  return {x: g.x(k[0]) * sx, y: g.y(k[1]) * sy};
}
function setupStrip() {
  const c = $('strip');
  let drag = null;
  const at = (ev) => [ev.offsetX * c.width / c.clientWidth, ev.offsetY * c.height / c.clientHeight];
  c.addEventListener('mousedown', (ev) => {
    const [x, y] = at(ev);
    let best = 8;
    stripEntries().forEach((e, lane) => {
      if (e.owner === 'rig') return;  // the file's, shown only
      const g = stripGeometry(e, lane);
      e.keys.forEach(([f, v], i) => {
        const d = Math.hypot(g.x(f) - x, g.y(v) - y);
        if (d < best) { best = d; drag = {path: e.path, i, lane}; }
      });
    });
    if (drag) {
      stripScales = {};
      for (const e of stripEntries()) stripScales[e.path] = laneScale(e);
    }
  });
  c.addEventListener('mousemove', (ev) => {
    if (!drag) return;
    const [x, y] = at(ev);
    const g = stripGeometry(stripEntries()[drag.lane], drag.lane);
    moveKey(drag.path, drag.i, g.frame(x), g.value(y));
  });
  window.addEventListener('mouseup', () => {
    if (!drag) return;
    drag = null;
    stripScales = null;
    drawStrip();
  });
}
window.tuneKeys = {toggleKey, moveKey, keyEntry, stripDot};
