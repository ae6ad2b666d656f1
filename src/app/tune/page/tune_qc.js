// The shot's QC over the frames (docs/tune.md, "QC over the shot"), drawn beside the keys'
// strip: per frame its parallax from the 0.1 to the 99.9 percentile (a bar; red when the frame
// is outside its limits) and its extremes (a line), the limits as a green band, and each blend's
// interval as the parallax band between its ends, so the frames where the depth budget breaks
// and where the blend lies then are seen together. From /api/qc (stamps and this session's
// frames); "Measure" composites every frame with the page's values (/api/qc-measure).
'use strict';

let qcFrames = null;  // /api/qc's answer
let qcAsked = 0;

async function refreshQcChart(measure = false) {
  const my = ++qcAsked;
  if (measure) $('qcsource').textContent = ' measuring every frame...';
  const res = await post(measure ? '/api/qc-measure' : '/api/qc', values);
  if (my !== qcAsked || res.status !== 200) {
    if (measure && res.status !== 200) $('qcsource').textContent = ' measuring stopped by a newer change';
    return;
  }
  qcFrames = await res.json();
  drawQcChart();
}

function drawQcChart() {
  const c = $('qcchart'), ctx = c.getContext('2d');
  ctx.clearRect(0, 0, c.width, c.height);
  if (!qcFrames) return;
  const fs = qcFrames.frames, lim = qcFrames.limits;
  const with_qc = fs.filter((f) => f.qc);
  let lo = lim.min_pct, hi = lim.max_pct;
  for (const f of fs) {
    if (f.qc) { lo = Math.min(lo, f.qc.parallax_pct.min ?? lo); hi = Math.max(hi, f.qc.parallax_pct.max ?? hi); }
    for (const b of f.blends) { lo = Math.min(lo, b.p_start_pct); hi = Math.max(hi, b.p_end_pct); }
  }
  const pad = 0.08 * (hi - lo || 1);
  lo -= pad; hi += pad;
  const X0 = 34, W = c.width - X0 - 6, Y0 = 6, Hh = c.height - 22;
  const f0 = fs[0].frame, f1 = Math.max(fs[fs.length - 1].frame, f0 + 1);
  const x = (f) => X0 + (f - f0) / (f1 - f0) * W, y = (p) => Y0 + (hi - p) / (hi - lo) * Hh;
  const col = Math.max(2, Math.min(12, W / fs.length - 1));
  ctx.fillStyle = 'rgba(123,216,143,0.15)';
  ctx.fillRect(X0, y(lim.max_pct), W, y(lim.min_pct) - y(lim.max_pct));
  ctx.fillStyle = '#555';
  ctx.fillRect(X0, y(0), W, 1);  // the screen plane
  // The blends' intervals: the parallax between their ends, frame by frame.
  ctx.fillStyle = 'rgba(108,180,255,0.25)';
  for (let m = 0; m < (fs[0].blends || []).length; ++m) {
    ctx.beginPath();
    const pts = fs.filter((f) => f.blends[m]);
    pts.forEach((f, i) => (i ? ctx.lineTo : ctx.moveTo).call(ctx, x(f.frame), y(f.blends[m].p_end_pct)));
    pts.slice().reverse().forEach((f) => ctx.lineTo(x(f.frame), y(f.blends[m].p_start_pct)));
    ctx.closePath();
    ctx.fill();
  }
  for (const f of with_qc) {
    const p = f.qc.parallax_pct;
    if (p.p001 === null || p.p999 === null) continue;
    ctx.fillStyle = f.qc.within_limits ? '#aab' : '#ff7a6e';
    ctx.fillRect(x(f.frame) - col / 2, y(p.p999), col, Math.max(1, y(p.p001) - y(p.p999)));
    ctx.fillRect(x(f.frame) - 0.5, y(p.max), 1, y(p.min) - y(p.max));
  }
  ctx.fillStyle = 'rgba(255,211,108,0.7)';
  ctx.fillRect(x(values.frame) - 0.5, Y0, 1, Hh);
  ctx.font = '11px sans-serif';
  ctx.fillStyle = '#888';
  ctx.fillText(`${fmt(hi, 2)}%`, 0, Y0 + 9);
  ctx.fillText(`${fmt(lo, 2)}%`, 0, Y0 + Hh);
  ctx.fillText(`${f0}`, X0, c.height - 4);
  ctx.fillText(`${f1}`, X0 + W - 30, c.height - 4);
  const stamps = with_qc.filter((f) => f.source === 'stamp').length;
  $('qcsource').textContent = ` ${with_qc.length} of ${fs.length} frames with QC ` +
      `(${stamps} from stamps, ${with_qc.length - stamps} composited here)`;
}

function setupQcChart() {
  $('qcmeasure').onclick = () => refreshQcChart(true);
}
window.tuneQc = {refreshQcChart, frames: () => qcFrames};
