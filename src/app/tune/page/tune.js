// The tune page: controls for every blend key, the composite's views, the p_c(z) plot, Save.
// Talks only to the server that served it (every request carries the run's token).
'use strict';

const token = new URLSearchParams(location.search).get('token') || '';
const $ = (id) => document.getElementById(id);

// Every blend key of the shot file (docs/shot-file.md) with its control's kind and range: the
// server's table (blend_keys_json), in /api/state.
let KEYS = [];

let state = null;        // /api/state
let values = null;       // {blends: [...], frame}: what the controls say, at the frame shown
let saved = null;        // the values saved last
let stash = null;        // A/B: the values put aside while B shows the saved ones
let view = 'anaglyph';
let seq = 0;             // the newest change
let shown = null;        // {canvas, frameWidth, frameHeight, meta}: the image drawn
let wiggleEye = 0;
let zoom = {scale: 0, x: 0, y: 0};  // scale 0: fit
window.tuneFigures = [];  // per change: first preview and full frame latency (ms), the splits

function api(path, options = {}) {
  options.headers = Object.assign({'X-Multirig-Token': token}, options.headers || {});
  return fetch(path, options);
}
function post(path, body) {
  return api(path, {method: 'POST', headers: {'Content-Type': 'application/json'},
                    body: JSON.stringify(body)});
}
function setStatus(text, kind) {
  const s = $('status');
  s.textContent = text;
  s.className = 'status ' + (kind || '');
}
const clone = (v) => JSON.parse(JSON.stringify(v));
const fmt = (v, d = 3) => (Math.abs(v) >= 1e4 || (v !== 0 && Math.abs(v) < 1e-3)) ? v.toExponential(2)
                                                                             : (+v.toFixed(d)).toString();

// ---- controls ----------------------------------------------------------------------------
function depthRange() {
  const e = state.histogram.edges;
  let lo = e.length ? e[0] : 0.1, hi = e.length ? e[e.length - 1] : 1000;
  for (const b of values.blends) { lo = Math.min(lo, b.start); hi = Math.max(hi, b.end); }
  return [Math.max(1e-3, lo * 0.8), hi * 1.25];
}
function toSlider(k, v) {
  if (k.kind === 'depth') { const [lo, hi] = depthRange(); return 1000 * Math.log(v / lo) / Math.log(hi / lo); }
  if (k.kind === 'log') return 1000 * Math.log(v / k.min) / Math.log(k.max / k.min);
  return 1000 * (v - k.min) / (k.max - k.min);
}
function fromSlider(k, s) {
  const t = s / 1000;
  if (k.kind === 'depth') { const [lo, hi] = depthRange(); return +(lo * Math.pow(hi / lo, t)).toPrecision(4); }
  if (k.kind === 'log') return +(k.min * Math.pow(k.max / k.min, t)).toPrecision(3);
  return +(k.min + t * (k.max - k.min)).toPrecision(3);
}

function buildControls() {
  const root = $('blends');
  root.innerHTML = '';
  values.blends.forEach((b, m) => {
    const fs = document.createElement('fieldset');
    const rigs = state.rigs;
    fs.innerHTML = `<legend>blends[${m}]: ${rigs[m].name} &rarr; ${rigs[m + 1].name}</legend>`;
    const whole = document.createElement('div');
    whole.className = 'msg';
    whole.id = `b${m}-msg`;
    for (const k of KEYS) {
      const row = document.createElement('div');
      row.className = 'row';
      const id = `b${m}-${k.key}`;
      let html = `<label for="${id}">${k.key}</label>`;
      if (k.kind === 'choice') {
        html += `<select id="${id}">${k.choices.map((c) => `<option>${c}</option>`).join('')}</select><span></span><span></span>`;
      } else if (k.kind === 'bool') {
        html += `<input type="checkbox" id="${id}"><span></span><span></span>`;
      } else {
        // A numeric value may be keyed (tune_keys.js): its Key button and its keys near here.
        html += `<input type="range" min="0" max="1000" step="1" id="${id}-slider">` +
                `<input type="number" step="any" id="${id}">` +
                `<button class="keybtn" id="${id}-key" title="Set or remove a key at this frame">&#9670;</button>` +
                `<div class="keyinfo" id="${id}-keys"></div>`;
      }
      html += `<div class="msg" id="${id}-msg"></div>`;
      row.innerHTML = html;
      fs.appendChild(row);
    }
    fs.appendChild(whole);
    root.appendChild(fs);
    for (const k of KEYS) {
      const id = `b${m}-${k.key}`;
      const el = $(id);
      if (k.kind === 'choice') el.addEventListener('change', (e) => changed(e, m, k.key, el.value));
      else if (k.kind === 'bool') el.addEventListener('change', (e) => changed(e, m, k.key, el.checked));
      else {
        // Typing a number: the value as typed (the server refuses what the shot file would).
        el.addEventListener('input', (e) => {
          const v = el.value === '' ? NaN : Number(el.value);
          if (!Number.isNaN(v)) $(id + '-slider').value = toSlider(k, v);
          changed(e, m, k.key, Number.isNaN(v) ? el.value : v);
        });
        $(id + '-slider').addEventListener('input', (e) => {
          const v = fromSlider(k, Number(e.target.value));
          el.value = v;
          changed(e, m, k.key, v);
        });
        $(id + '-key').addEventListener('click', () => toggleKey(m, k.key));
      }
    }
  });
  showValues();
}

function showValues() {
  values.blends.forEach((b, m) => {
    for (const k of KEYS) {
      const el = $(`b${m}-${k.key}`);
      if (k.kind === 'bool') el.checked = !!b[k.key];
      else el.value = b[k.key];
      if (k.kind !== 'choice' && k.kind !== 'bool' && typeof b[k.key] === 'number')
        $(`b${m}-${k.key}-slider`).value = toSlider(k, b[k.key]);
    }
  });
  drawHistogram();
}

function changed(event, m, key, value) {
  values.blends[m][key] = value;
  if (setKeyHere(m, key, value)) { showKeys(); drawStrip(); }
  if (stash) { stash = null; showAB(); }
  update(event.timeStamp);
}

function showRefusals(refusals) {
  document.querySelectorAll('.msg').forEach((e) => { if (e.id !== 'dmsg') e.textContent = ''; });
  for (const r of refusals) {
    const m = /^blends\[(\d+)\](?:\.(\w+))?/.exec(r.field);
    let el = null;
    if (m) el = $(m[2] ? `b${m[1]}-${m[2]}-msg` : `b${m[1]}-msg`);
    (el || $(m ? `b${m[1]}-msg` : 'b0-msg')).textContent = r.message;
  }
}

// ---- one change: check, a preview of every k-th row, then the full frame -------------------
async function update(t0 = performance.now()) {
  const my = ++seq;
  const figure = {start: values.blends[0].start, frame: values.frame};
  setStatus('preview', 'busy');
  const steps = state.preview_step > 1 ? ['auto', 1] : [1];
  // The first image is asked for beside the check, not after it: the server checks a render's
  // values itself (a refused value is a 422 with the same refusals), so the preview does not
  // wait for the check's round trip.
  const first = render(steps[0], my).catch(() => null);
  let check;
  try {
    check = await (await post('/api/check', values)).json();
  } catch (e) { setStatus('server unreachable: ' + e.message, 'refused'); return; }
  if (my !== seq) return;
  if (check.rigs) state.rigs = check.rigs;  // the frame's own (typed, or its renders')
  takeKeyedValues(check);
  showRefusals(check.refusals);
  if (check.analysis) drawPlots(check.analysis);
  if (check.refusals.length) {
    setStatus('refused: the last good image stays', 'refused');
    return;
  }
  for (const [i, step] of steps.entries()) {
    setStatus(step === 1 ? 'compositing the full frame' : 'preview', 'busy');
    const r = await (i === 0 ? first : render(step, my));
    if (!r) return;  // superseded by a newer change, or refused
    const td = performance.now();
    await drawImage(r);
    const ms = performance.now() - t0;
    r.meta.draw_ms = performance.now() - td;
    if (r.meta.step > 1) { figure.first_ms = ms; figure.preview = r.meta; }
    else {
      figure.full_ms = ms;
      if (figure.first_ms === undefined) figure.first_ms = ms;
      figure.full = r.meta;
    }
    showFigures(figure);
  }
  window.tuneFigures.push(figure);
  setStatus('ready', 'ready');
  refreshQcChart();  // this frame's QC is now the values shown
}

async function render(step, my) {
  const format = $('format').value;
  const v = view === 'wiggle' ? 'sbs' : view;
  let res;
  // A 409 while this change is still the newest: an older request of this page reached the
  // server after it (requests on two connections may overtake each other) and superseded it.
  // It is asked for again, a few times, so that the newest values are always composited.
  for (let tries = 0; ; ++tries) {
    res = await post(`/api/render?view=${v}&step=${step}&format=${format}`, values);
    if (my !== seq) return null;
    if (res.status !== 409) break;
    if (tries === 4) return null;
  }
  if (res.status !== 200) {
    const j = await res.json();
    if (j.refusals) showRefusals(j.refusals);
    setStatus(j.error || 'refused: the last good image stays', 'refused');
    return null;
  }
  const meta = JSON.parse(res.headers.get('X-Multirig-Meta'));
  const tHeaders = performance.now();
  const bytes = await res.arrayBuffer();
  meta.receive_ms = performance.now() - tHeaders;
  meta.bytes = bytes.byteLength;
  if (my !== seq) return null;
  return {meta, bytes};
}

async function drawImage(r) {
  const {meta, bytes} = r;
  const c = document.createElement('canvas');
  c.width = meta.width;
  c.height = meta.height;
  const ctx = c.getContext('2d');
  if (meta.format === 'png') {
    const bmp = await createImageBitmap(new Blob([bytes], {type: 'image/png'}));
    ctx.drawImage(bmp, 0, 0);
  } else {
    ctx.putImageData(new ImageData(new Uint8ClampedArray(bytes), meta.width, meta.height), 0, 0);
  }
  if (meta.histogram) { state.histogram = meta.histogram; drawHistogram(); }
  showFrame(meta.frame);
  const sbs = meta.view === 'sbs';
  shown = {canvas: c, meta, frameWidth: meta.frame_width * (sbs && view !== 'wiggle' ? 2 : 1),
           frameHeight: meta.frame_height};
  paint();
  showLegend(meta);
  if (meta.qc) showQc(meta.qc);
  await new Promise((resolve) => requestAnimationFrame(resolve));
}

// ---- the viewport: zoom and pan ---------------------------------------------------------
function paint() {
  const canvas = $('image');
  const stage = $('stage');
  const dpr = window.devicePixelRatio || 1;
  canvas.width = Math.max(1, Math.round(stage.clientWidth * dpr));
  canvas.height = Math.max(1, Math.round(stage.clientHeight * dpr));
  const ctx = canvas.getContext('2d');
  ctx.fillStyle = '#000';
  ctx.fillRect(0, 0, canvas.width, canvas.height);
  if (!shown) return;
  const fw = shown.frameWidth, fh = shown.frameHeight;
  if (zoom.scale === 0) {
    const s = Math.min(canvas.width / fw, canvas.height / fh);
    zoom.fitScale = s;
    zoom.x = (canvas.width - fw * s) / 2;
    zoom.y = (canvas.height - fh * s) / 2;
  }
  const s = zoom.scale || zoom.fitScale;
  ctx.imageSmoothingEnabled = s < 1 || shown.meta.step > 1;
  let sx = 0, sw = shown.canvas.width;
  if (view === 'wiggle') { sw = shown.canvas.width / 2; sx = wiggleEye * sw; }
  ctx.drawImage(shown.canvas, sx, 0, sw, shown.canvas.height, zoom.x, zoom.y, fw * s, fh * s);
  $('zoomtext').textContent = `${Math.round(s * 100)}%` + (Math.abs(s - 1) < 1e-9 ? ' (1:1)' : '');
}

function zoomAt(factor, cx, cy) {
  const s = zoom.scale || zoom.fitScale || 1;
  const n = Math.min(32, Math.max(0.02, s * factor));
  zoom.x = cx - (cx - zoom.x) * n / s;
  zoom.y = cy - (cy - zoom.y) * n / s;
  zoom.scale = n;
  paint();
}

function setupViewport() {
  const stage = $('stage');
  const dpr = () => window.devicePixelRatio || 1;
  stage.addEventListener('wheel', (e) => {
    e.preventDefault();
    zoomAt(e.deltaY < 0 ? 1.25 : 0.8, e.offsetX * dpr(), e.offsetY * dpr());
  }, {passive: false});
  let drag = null;
  stage.addEventListener('mousedown', (e) => {
    if (!zoom.scale) zoom.scale = zoom.fitScale;
    drag = {x: e.clientX, y: e.clientY, zx: zoom.x, zy: zoom.y};
  });
  window.addEventListener('mousemove', (e) => {
    if (!drag) return;
    zoom.x = drag.zx + (e.clientX - drag.x) * dpr();
    zoom.y = drag.zy + (e.clientY - drag.y) * dpr();
    paint();
  });
  window.addEventListener('mouseup', () => { drag = null; });
  window.addEventListener('resize', paint);
  $('fit').onclick = () => { zoom.scale = 0; paint(); };
  $('one').onclick = () => {
    const c = $('image');
    zoomAt(1 / (zoom.scale || zoom.fitScale), c.width / 2, c.height / 2);
  };
  $('zin').onclick = () => zoomAt(1.25, $('image').width / 2, $('image').height / 2);
  $('zout').onclick = () => zoomAt(0.8, $('image').width / 2, $('image').height / 2);
  document.querySelectorAll('#views button').forEach((b) => {
    b.onclick = () => {
      document.querySelectorAll('#views button').forEach((x) => x.classList.remove('on'));
      b.classList.add('on');
      view = b.dataset.view;
      zoom.scale = 0;
      update();
    };
  });
  $('format').onchange = () => update();
  // Wiggle: the two eyes alternating, each shown 125 ms (4 Hz).
  setInterval(() => { if (view === 'wiggle' && shown) { wiggleEye ^= 1; paint(); } }, 125);
}

function showLegend(meta) {
  const l = $('legend');
  if (meta.view === 'parallax') {
    const p = meta.parallax_max;
    l.innerHTML = `parallax, left eye: <span>${fmt(-p, 1)} px (in front)</span><span class="bar"></span>` +
                  `<span>${fmt(p, 1)} px</span> (0: on the screen plane; grey: nothing)`;
  } else if (meta.view === 'difference') {
    l.textContent = '|tuned - hard cut at mid-blend| x 4, left eye, as shown';
  } else if (view === 'wiggle') {
    l.textContent = 'wiggle: left and right alternating at 4 Hz';
  } else {
    l.textContent = '';
  }
  if (meta.warnings && meta.warnings.length) l.textContent += '  warning: ' + meta.warnings.join('; ');
}

function showFigures(f) {
  const split = (m) => m ? `composite ${fmt(m.composite_ms, 1)} ms, encode ${fmt(m.encode_ms, 1)} ms, ` +
      `send (last image) ${fmt(m.last_send.ms, 1)} ms, receive ${fmt(m.receive_ms, 1)} ms, ` +
      `draw ${fmt(m.draw_ms || 0, 1)} ms, ` +
      `${(m.bytes / 1024).toFixed(0)} KiB, ${m.width}x${m.height}` : '';
  let t = `first image ${fmt(f.first_ms || 0, 0)} ms`;
  if (f.preview) t += ` (every ${f.preview.step}th row: ${split(f.preview)})`;
  if (f.full_ms !== undefined) t += `\nfull frame ${fmt(f.full_ms, 0)} ms (${split(f.full)})`;
  $('figures').textContent = t;
  $('figures').style.whiteSpace = 'pre';
}

// The stereo QC figures (depth budget, window violations, parallax histogram) of the QC issue:
// /api/state's and /api/render's "qc" once the composite computes them. Until a chart is made
// for them, their JSON is shown as it comes.
// The stereo QC of the full frame (docs/qc.md): the depth budget against the shot's limits, the
// pixels outside them, window violations, and the verdict `multirig qc` gives.
function showQc(qc) {
  const body = $('qcbody');
  body.classList.remove('placeholder');
  const pct = (v) => (v === null || v === undefined ? '-' : v.toFixed(2) + ' %');
  const p = qc.parallax_pct, l = qc.limits;
  const rows = [
    ['limits', `${l.preset || 'numbers'}: ${pct(l.min_pct)} to ${pct(l.max_pct)}`],
    ['0.1 / 99.9 %', `${pct(p.p001)} to ${pct(p.p999)}`],
    ['extremes', `${pct(p.min)} to ${pct(p.max)}`],
    ['budget', `${pct(qc.budget_pct.used)} of ${pct(qc.budget_pct.limits)}`],
    ['outside', `${qc.outside_limits.pixels} px (${(100 * qc.outside_limits.share).toFixed(2)} %)`],
  ];
  for (const v of qc.window_violations)
    rows.push([`window ${v.edge}`, `${v.pixels} px, worst ${v.worst_px.toFixed(1)} px, ` +
                                   `floating window ${v.window_px} px (${v.severity})`]);
  rows.push(['verdict', qc.within_limits ? 'within the limits' : 'outside the limits']);
  body.innerHTML = '';
  const table = document.createElement('table');
  for (const [k, v] of rows) {
    const tr = table.insertRow();
    tr.insertCell().textContent = k;
    tr.insertCell().textContent = v;
  }
  table.id = 'qctable';
  table.dataset.within = qc.within_limits ? '1' : '0';
  body.appendChild(table);
}

// ---- p_c(z) of analyze, and the depth histogram ---------------------------------------------
function drawPlots(analysis) {
  const root = $('plots');
  root.innerHTML = '';
  let numbers = '';
  analysis.blends.forEach((b, m) => {
    const c = document.createElement('canvas');
    c.className = 'plot';
    c.width = 400;
    c.height = 170;
    root.appendChild(c);
    const ctx = c.getContext('2d');
    const all = b.p_near.concat(b.p_far, b.p_composite);
    const lo = Math.min(...all), hi = Math.max(...all);
    const X = (z) => 40 + (z - b.z[0]) / (b.z[b.z.length - 1] - b.z[0]) * 350;
    const Y = (p) => 155 - (p - lo) / Math.max(1e-9, hi - lo) * 140;
    ctx.font = '11px sans-serif';
    ctx.fillStyle = '#888';
    ctx.fillText(`${fmt(hi, 2)} px`, 2, 14);
    ctx.fillText(`${fmt(lo, 2)} px`, 2, 158);
    ctx.fillText(`z ${fmt(b.start, 2)}`, 40, 168);
    ctx.fillText(`${fmt(b.end, 2)}`, 360, 168);
    const line = (ps, colour, width) => {
      ctx.strokeStyle = colour;
      ctx.lineWidth = width;
      ctx.beginPath();
      ps.forEach((p, i) => (i ? ctx.lineTo : ctx.moveTo).call(ctx, X(b.z[i]), Y(p)));
      ctx.stroke();
    };
    line(b.p_near, '#6cb4ff', 1);
    line(b.p_far, '#ffb46c', 1);
    line(b.p_composite, b.monotone ? '#7bd88f' : '#ff7a6e', 2);
    for (const [z0, z1] of b.reversals) {
      ctx.fillStyle = 'rgba(255,80,80,0.25)';
      ctx.fillRect(X(z0), 5, Math.max(2, X(z1) - X(z0)), 150);
    }
    ctx.fillStyle = '#6cb4ff'; ctx.fillText(`p_${b.near}`, 300, 14);
    ctx.fillStyle = '#ffb46c'; ctx.fillText(`p_${b.far}`, 300, 26);
    ctx.fillStyle = b.monotone ? '#7bd88f' : '#ff7a6e'; ctx.fillText('p_c', 300, 38);
    const mid = b.p_composite[Math.floor(b.p_composite.length / 2)];
    numbers += `blends[${m}]: p_${b.near}(start) ${fmt(b.p_near_start, 3)} px, p_c(mid) ${fmt(mid, 3)} px, ` +
               `p_${b.far}(end) ${fmt(b.p_far_end, 3)} px\n` +
               `  ${b.consistent ? 'consistent' : 'NOT consistent'}, ` +
               `${b.monotone ? 'monotone' : 'depth reversal'}, slope jumps ${fmt(b.slope_jump_start, 4)} / ` +
               `${fmt(b.slope_jump_end, 4)} px/unit\n`;
  });
  $('numbers').textContent = numbers;
  const body = $('rigs').querySelector('tbody');
  body.innerHTML = '';
  analysis.rigs.forEach((r, k) => {
    const rig = state.rigs[k];
    const conv = rig.convergence === null ? `HIT ${fmt(rig.hit_px, 2)} px` : fmt(rig.convergence, 3);
    const tr = document.createElement('tr');
    tr.innerHTML = `<td>${r.name}</td><td>${fmt(rig.interaxial, 4)}</td><td>${conv}</td>` +
                   `<td>${fmt(r.near, 3)}</td><td>${r.far === null ? 'inf' : fmt(r.far, 3)}</td>`;
    body.appendChild(tr);
  });
}

const H = {x0: 10, w: 380, y0: 8, h: 80};
function histX(z) {
  const [lo, hi] = depthRange();
  return H.x0 + Math.log(z / lo) / Math.log(hi / lo) * H.w;
}
function histZ(x) {
  const [lo, hi] = depthRange();
  return lo * Math.pow(hi / lo, (x - H.x0) / H.w);
}
function drawHistogram() {
  const c = $('histogram');
  const ctx = c.getContext('2d');
  ctx.clearRect(0, 0, c.width, c.height);
  const {edges, counts} = state.histogram;
  const max = Math.max(1, ...counts);
  ctx.fillStyle = '#556';
  counts.forEach((n, k) => {
    const x0 = histX(edges[k]), x1 = histX(edges[k + 1]);
    const h = Math.sqrt(n / max) * H.h;
    ctx.fillRect(x0, H.y0 + H.h - h, Math.max(1, x1 - x0 - 0.5), h);
  });
  ctx.font = '11px sans-serif';
  ctx.fillStyle = '#888';
  const [lo, hi] = depthRange();
  ctx.fillText(`z ${fmt(lo, 2)}`, H.x0, 104);
  ctx.fillText(`${fmt(hi, 2)} (log)`, H.x0 + H.w - 60, 104);
  values.blends.forEach((b, m) => {
    if (typeof b.start !== 'number' || typeof b.end !== 'number') return;
    ctx.fillStyle = 'rgba(108,180,255,0.15)';
    ctx.fillRect(histX(b.start), H.y0, histX(b.end) - histX(b.start), H.h);
    for (const [key, colour] of [['start', '#7bd88f'], ['end', '#ffb46c']]) {
      ctx.fillStyle = colour;
      ctx.fillRect(histX(b[key]) - 1.5, H.y0, 3, H.h);
      ctx.fillText(`${key}${m}`, histX(b[key]) - 12, H.y0 + 8 + (key === 'end' ? 10 : 0));
    }
  });
}
function setupHistogram() {
  const c = $('histogram');
  let drag = null;
  const at = (e) => e.offsetX * c.width / c.clientWidth;
  c.addEventListener('mousedown', (e) => {
    const x = at(e);
    let best = 8;
    values.blends.forEach((b, m) => {
      for (const key of ['start', 'end']) {
        const d = Math.abs(histX(b[key]) - x);
        if (d < best) { best = d; drag = {m, key}; }
      }
    });
  });
  c.addEventListener('mousemove', (e) => {
    if (!drag) return;
    const v = +histZ(at(e)).toPrecision(4);
    values.blends[drag.m][drag.key] = v;
    showValues();
    changed(e, drag.m, drag.key, v);
  });
  window.addEventListener('mouseup', () => { drag = null; });
}

// ---- frames: the slider and the arrow keys over the shot's range -----------------------------
// A frame switch is a change like any other: the values go with their frame, the server reads
// a frame it does not keep in the background, and the image shown stays until the new one comes.
function setupFrames() {
  const slider = $('frameslider');
  slider.max = state.frames.length - 1;
  slider.value = state.frames.indexOf(values.frame);
  $('framebar').hidden = state.frames.length < 2;
  slider.addEventListener('input', (e) => setFrame(state.frames[Number(slider.value)], e.timeStamp));
  showFrame();
}
function setFrame(frame, t0 = performance.now()) {
  if (frame === values.frame || !state.frames.includes(frame)) return;
  values.frame = frame;
  $('frameslider').value = state.frames.indexOf(frame);
  showFrame(shown && shown.meta.frame);
  update(t0);
}
function stepFrame(by, t0) {
  const k = state.frames.indexOf(values.frame) + by;
  if (k >= 0 && k < state.frames.length) setFrame(state.frames[k], t0);
}
// `drawn`: the frame of the image on the page (it stays while another is read).
function showFrame(drawn = values.frame) {
  if (typeof drawStrip === 'function' && values.keys) { showKeys(); drawStrip(); }
  const n = state.frames.length, k = state.frames.indexOf(values.frame);
  $('frametext').textContent = `${values.frame} (${k + 1} of ${n})` +
      (drawn !== undefined && drawn !== values.frame ? `, showing ${drawn}` : '');
  $('shot').textContent = `${state.shot}, frame ${values.frame}, ${state.width}x${state.height}`;
}
window.tuneSetFrame = setFrame;

// ---- A/B, Save, Save as, Composite frame ----------------------------------------------------
function showAB() {
  const ab = $('ab');
  ab.textContent = stash ? 'B: the values saved last' : 'A: your values';
  ab.className = stash ? 'ab b' : 'ab';
}
function toggleAB() {
  if (stash) { values = Object.assign(stash, {frame: values.frame}); stash = null; }
  else { stash = values; values = Object.assign(clone(saved), {frame: values.frame}); }
  showAB();
  showValues();
  update();
}

async function saveFlow(as) {
  const d = $('dialog');
  $('dtitle').textContent = as ? 'Save as a new shot file' : 'Save the changed blend keys';
  $('dname').hidden = !as;
  $('ddiff').textContent = '';
  $('dmsg').textContent = '';
  $('dconfirm').disabled = true;
  let draft = null;
  const preview = async () => {
    const body = {blends: values.blends, keys: values.keys, frame: values.frame, confirm: false};
    if (as) body.name = $('name').value;
    const res = await post(as ? '/api/save-as' : '/api/save', body);
    const j = await res.json();
    if (res.status !== 200) {
      $('dmsg').textContent = j.error || j.refusals.map((r) => r.message).join('\n');
      return;
    }
    draft = body;
    $('ddiff').textContent = `${j.file}\n` + (j.changed.length ? j.changed.join('\n') + '\n\n' + j.diff
                                                              : '(no blend key changed)');
    $('dconfirm').disabled = false;
  };
  $('dnext').onclick = (e) => { e.preventDefault(); preview(); };
  if (!as) await preview();
  d.returnValue = '';
  d.showModal();
  d.onclose = async () => {
    if (d.returnValue !== 'confirm' || !draft) return;
    draft.confirm = true;
    const res = await post(as ? '/api/save-as' : '/api/save', draft);
    const j = await res.json();
    if (res.status !== 200) { setStatus(j.error || 'not saved', 'refused'); return; }
    state = Object.assign(state, j.state);
    saved = clone(state.saved);
    showFrame();
    setStatus('saved ' + j.file, 'ready');
  };
}

async function compositeFrame() {
  if (JSON.stringify(values) !== JSON.stringify(saved) &&
      !confirm('Composite frame composites the shot file as saved, not your unsaved values. Go on?'))
    return;
  const res = await post('/api/composite-frame', {});
  const j = await res.json();
  if (res.status !== 202) { $('jobtext').textContent = j.error; return; }
  const bar = $('jobbar');
  bar.hidden = false;
  const poll = async () => {
    const s = await (await api('/api/job')).json();
    bar.max = s.total || 1;
    bar.value = s.done;
    if (s.state === 'running') {
      $('jobtext').textContent = ` frame job: ${s.done}/${s.total} rows`;
      setTimeout(poll, 250);
    } else {
      bar.hidden = true;
      $('jobtext').textContent = s.state === 'done'
          ? `frame written in ${fmt(s.seconds, 2)} s: ${s.written.join(', ')}` : `frame job failed: ${s.message}`;
    }
  };
  poll();
}

async function main() {
  state = await (await api('/api/state')).json();
  KEYS = state.blend_keys;
  saved = clone(state.saved);
  values = Object.assign({keys: []}, clone(state.saved), {frame: state.frame});
  setupFrames();
  if (state.qc) showQc(state.qc);
  buildControls();
  setupViewport();
  setupHistogram();
  setupStrip();
  setupQcChart();
  showKeys();
  drawStrip();
  $('save').onclick = () => saveFlow(false);
  $('saveas').onclick = () => saveFlow(true);
  $('abbutton').onclick = toggleAB;
  $('frame').onclick = compositeFrame;
  window.addEventListener('keydown', (e) => {
    if (/INPUT|SELECT|TEXTAREA/.test(e.target.tagName)) return;
    if (e.key === 'b' || e.key === 'B') toggleAB();
    if (e.key === 'ArrowLeft' || e.key === 'ArrowRight') {
      e.preventDefault();
      stepFrame(e.key === 'ArrowLeft' ? -1 : 1, e.timeStamp);
    }
  });
  update();
}
main();
