// zmpwalk report: time plots (canvas) and a 3D replay (canvas 2D, painter's algorithm).
// Everything needed is in the page: the data block <script id="data"> holds base64 float32 arrays.
"use strict";
(function () {
  const D = JSON.parse(document.getElementById("data").textContent);
  function f32(b64) {
    const bin = atob(b64);
    const bytes = new Uint8Array(bin.length);
    for (let i = 0; i < bin.length; i++) bytes[i] = bin.charCodeAt(i);
    return new Float32Array(bytes.buffer);
  }
  const S = {};
  for (const k in D.series) S[k] = f32(D.series[k]);
  const t0 = D.t0, t1 = D.duration;
  const state = { t: t0, playing: false, speed: 1, follow: true, listeners: [] };
  function setTime(t) {
    state.t = Math.min(Math.max(t, t0), t1);
    for (const f of state.listeners) f(state.t);
  }
  window.zmpwalkReport = { setTime: (t) => setTime(t), get time() { return state.t; } };

  // ---------------------------------------------------------------- time plots
  function niceTicks(lo, hi, n) {
    const span = hi - lo;
    if (!(span > 0)) return [lo];
    const raw = span / n, mag = Math.pow(10, Math.floor(Math.log10(raw)));
    const step = [1, 2, 5, 10].map((m) => m * mag).find((s) => s >= raw) || 10 * mag;
    const out = [];
    for (let v = Math.ceil(lo / step) * step; v <= hi + 1e-12; v += step) out.push(Math.abs(v) < step * 1e-9 ? 0 : v);
    return out;
  }
  function fmt(v) {
    if (!isFinite(v)) return "-";
    const a = Math.abs(v);
    return a !== 0 && (a < 1e-3 || a >= 1e5) ? v.toExponential(2) : +v.toPrecision(4) + "";
  }
  const xRange = { lo: t0, hi: t1 };
  const plots = [];
  function redrawPlots() { for (const p of plots) p.draw(); }

  function Plot(fig) {
    const root = document.getElementById(fig.id);
    const title = document.createElement("div");
    title.innerHTML = "<b></b>";
    title.firstChild.textContent = fig.title + " [" + fig.unit + "]";
    const keys = document.createElement("div");
    keys.className = "keys";
    const cv = document.createElement("canvas");
    const tip = document.createElement("div");
    tip.className = "tip";
    root.append(title, keys, cv, tip);
    const lines = fig.lines.map((l) => ({ ...l, T: S[l.t], Y: S[l.y], on: true }));
    for (const l of lines) {
      const s = document.createElement("span");
      s.innerHTML = '<span style="color:' + l.color + '">&#9644;</span> ';
      s.append(document.createTextNode(l.label));
      s.onclick = () => { l.on = !l.on; s.classList.toggle("off", !l.on); draw(); };
      keys.append(s);
    }
    const pad = { l: 56, r: 10, t: 8, b: 24 };
    let hoverX = null, drag = null;
    function size() {
      const dpr = window.devicePixelRatio || 1;
      const w = cv.clientWidth || 900, h = cv.clientHeight || 240;
      if (cv.width !== Math.round(w * dpr)) { cv.width = Math.round(w * dpr); cv.height = Math.round(h * dpr); }
      return { w, h, dpr };
    }
    function yRange() {
      let lo = Infinity, hi = -Infinity;
      for (const l of lines) {
        if (!l.on) continue;
        for (let i = 0; i < l.T.length; i++) {
          const t = l.T[i];
          if (t < xRange.lo || t > xRange.hi) continue;
          const y = l.Y[i];
          if (isFinite(y)) { if (y < lo) lo = y; if (y > hi) hi = y; }
        }
      }
      if (fig.zero) { lo = Math.min(lo, 0); hi = Math.max(hi, 0); }
      if (!isFinite(lo)) { lo = -1; hi = 1; }
      if (hi - lo < 1e-9) { lo -= 0.5; hi += 0.5; }
      const m = 0.05 * (hi - lo);
      return { lo: lo - m, hi: hi + m };
    }
    function draw() {
      const { w, h, dpr } = size();
      const g = cv.getContext("2d");
      g.setTransform(dpr, 0, 0, dpr, 0, 0);
      g.clearRect(0, 0, w, h);
      const yr = yRange();
      const X = (t) => pad.l + ((t - xRange.lo) / (xRange.hi - xRange.lo)) * (w - pad.l - pad.r);
      const Yp = (y) => h - pad.b - ((y - yr.lo) / (yr.hi - yr.lo)) * (h - pad.t - pad.b);
      g.font = "11px sans-serif";
      g.fillStyle = "rgba(227,119,194,.18)";
      for (const [a, b] of fig.bands || []) g.fillRect(X(a), pad.t, Math.max(1, X(b) - X(a)), h - pad.t - pad.b);
      g.strokeStyle = "#e5e5e5"; g.fillStyle = "#555"; g.lineWidth = 1;
      g.textAlign = "right"; g.textBaseline = "middle";
      for (const v of niceTicks(yr.lo, yr.hi, 5)) {
        const y = Yp(v);
        g.beginPath(); g.moveTo(pad.l, y); g.lineTo(w - pad.r, y); g.stroke();
        g.fillText(fmt(v), pad.l - 4, y);
      }
      g.textAlign = "center"; g.textBaseline = "top";
      for (const v of niceTicks(xRange.lo, xRange.hi, 10)) {
        const x = X(v);
        g.beginPath(); g.moveTo(x, pad.t); g.lineTo(x, h - pad.b); g.stroke();
        g.fillText(fmt(v) + " s", x, h - pad.b + 4);
      }
      if (fig.zero && yr.lo < 0 && yr.hi > 0) {
        g.strokeStyle = "#999"; g.beginPath(); g.moveTo(pad.l, Yp(0)); g.lineTo(w - pad.r, Yp(0)); g.stroke();
      }
      g.save();
      g.beginPath(); g.rect(pad.l, pad.t, w - pad.l - pad.r, h - pad.t - pad.b); g.clip();
      for (const l of lines) {
        if (!l.on) continue;
        g.strokeStyle = l.color; g.lineWidth = l.width || 1.5;
        g.setLineDash(l.dash ? [5, 4] : []);
        g.beginPath();
        let pen = false;
        const n = l.T.length;
        // one vertex per sample inside the view (plus one either side)
        let i0 = 0; while (i0 < n - 1 && l.T[i0 + 1] < xRange.lo) i0++;
        for (let i = i0; i < n; i++) {
          const y = l.Y[i];
          if (!isFinite(y)) { pen = false; continue; }
          const x = X(l.T[i]), yy = Yp(y);
          if (pen) g.lineTo(x, yy); else { g.moveTo(x, yy); pen = true; }
          if (l.T[i] > xRange.hi) break;
        }
        g.stroke();
      }
      g.setLineDash([]);
      // timeline cursor
      g.strokeStyle = "#000"; g.lineWidth = 1;
      const xc = X(state.t);
      g.beginPath(); g.moveTo(xc, pad.t); g.lineTo(xc, h - pad.b); g.stroke();
      if (drag && drag.moved) {
        g.fillStyle = "rgba(31,119,180,.15)";
        g.fillRect(Math.min(drag.x0, drag.x1), pad.t, Math.abs(drag.x1 - drag.x0), h - pad.t - pad.b);
      }
      if (hoverX !== null) {
        g.strokeStyle = "#888"; g.setLineDash([3, 3]);
        g.beginPath(); g.moveTo(hoverX, pad.t); g.lineTo(hoverX, h - pad.b); g.stroke();
        g.setLineDash([]);
      }
      g.restore();
      g.strokeStyle = "#999"; g.strokeRect(pad.l, pad.t, w - pad.l - pad.r, h - pad.t - pad.b);
    }
    function tAt(px) {
      const w = cv.clientWidth;
      return xRange.lo + ((px - pad.l) / (w - pad.l - pad.r)) * (xRange.hi - xRange.lo);
    }
    function nearest(T, t) {
      let lo = 0, hi = T.length - 1;
      while (hi - lo > 1) { const m = (lo + hi) >> 1; if (T[m] <= t) lo = m; else hi = m; }
      return Math.abs(T[hi] - t) < Math.abs(T[lo] - t) ? hi : lo;
    }
    function showTip(px, py) {
      const t = tAt(px);
      let s = "t = " + t.toFixed(3) + " s";
      for (const l of lines) if (l.on) s += "<br>" + l.label + ": " + fmt(l.Y[nearest(l.T, t)]) + " " + fig.unit;
      tip.innerHTML = s;
      tip.style.display = "block";
      const left = px + 14 + tip.offsetWidth > cv.clientWidth ? px - 14 - tip.offsetWidth : px + 14;
      tip.style.left = left + "px"; tip.style.top = (cv.offsetTop + Math.max(0, py - 20)) + "px";
    }
    cv.addEventListener("mousemove", (e) => {
      hoverX = e.offsetX;
      if (drag) { drag.x1 = e.offsetX; if (Math.abs(drag.x1 - drag.x0) > 4) drag.moved = true; }
      showTip(e.offsetX, e.offsetY);
      draw();
    });
    cv.addEventListener("mouseleave", () => { hoverX = null; tip.style.display = "none"; drag = null; draw(); });
    cv.addEventListener("mousedown", (e) => { drag = { x0: e.offsetX, x1: e.offsetX, moved: false }; });
    cv.addEventListener("mouseup", (e) => {
      if (!drag) return;
      if (drag.moved) {
        const a = tAt(Math.min(drag.x0, drag.x1)), b = tAt(Math.max(drag.x0, drag.x1));
        if (b - a > 1e-3) { xRange.lo = a; xRange.hi = b; }
      } else setTime(tAt(e.offsetX));
      drag = null;
      redrawPlots();
    });
    cv.addEventListener("dblclick", () => { xRange.lo = t0; xRange.hi = t1; redrawPlots(); });
    cv.addEventListener("wheel", (e) => {
      e.preventDefault();
      const t = tAt(e.offsetX), k = Math.exp(e.deltaY * 0.002);
      let lo = t - (t - xRange.lo) * k, hi = t + (xRange.hi - t) * k;
      lo = Math.max(lo, t0); hi = Math.min(hi, t1);
      if (hi - lo > 1e-3) { xRange.lo = lo; xRange.hi = hi; redrawPlots(); }
    }, { passive: false });
    return { draw };
  }
  for (const fig of D.figures) plots.push(Plot(fig));
  state.listeners.push(redrawPlots);
  window.addEventListener("resize", redrawPlots);

  // ---------------------------------------------------------------- 3D replay
  const SC = D.scene;
  const times = f32(SC.times), F = times.length;
  const shapes = SC.shapes, NS = shapes.length;
  const poses = SC.poses ? f32(SC.poses) : null;
  const com = f32(SC.com), zref = f32(SC.zmp_ref), zmp = f32(SC.zmp);
  const feet = f32(SC.feet), forces = f32(SC.forces);
  const canvas = document.getElementById("scene");
  const cam = { az: -2.2, el: 0.35, dist: 3.2, target: [0, 0, 0.5] };
  function frameIndex(t) {
    let lo = 0, hi = F - 1;
    if (t >= times[hi]) return hi;
    while (hi - lo > 1) { const m = (lo + hi) >> 1; if (times[m] <= t + 1e-9) lo = m; else hi = m; }
    return lo;
  }
  // unit geometry: box corners and faces, a 14-gon for cylinders
  const BOX_V = [[-1,-1,-1],[1,-1,-1],[1,1,-1],[-1,1,-1],[-1,-1,1],[1,-1,1],[1,1,1],[-1,1,1]];
  const BOX_F = [[0,3,2,1],[4,5,6,7],[0,1,5,4],[2,3,7,6],[1,2,6,5],[0,4,7,3]];
  const NC = 14, CIRCLE = [];
  for (let i = 0; i < NC; i++) CIRCLE.push([Math.cos((2 * Math.PI * i) / NC), Math.sin((2 * Math.PI * i) / NC)]);
  const LIGHT = norm3([0.4, 0.3, 1.0]);
  function norm3(v) { const n = Math.hypot(v[0], v[1], v[2]) || 1; return [v[0] / n, v[1] / n, v[2] / n]; }
  function sub(a, b) { return [a[0] - b[0], a[1] - b[1], a[2] - b[2]]; }
  function cross(a, b) { return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]; }
  function dot(a, b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

  function camera(w, h) {
    const ce = Math.cos(cam.el), se = Math.sin(cam.el), ca = Math.cos(cam.az), sa = Math.sin(cam.az);
    const back = [ce * ca, ce * sa, se]; // from target to eye
    const eye = [cam.target[0] + cam.dist * back[0], cam.target[1] + cam.dist * back[1], cam.target[2] + cam.dist * back[2]];
    const fwd = [-back[0], -back[1], -back[2]];
    const right = norm3(cross(fwd, [0, 0, 1]));
    const up = cross(right, fwd);
    const f = (0.5 * h) / Math.tan((0.5 * 45 * Math.PI) / 180);
    return {
      eye, fwd,
      view(p) { const d = sub(p, eye); return [dot(d, right), dot(d, up), dot(d, fwd)]; },
      proj(v) { return [0.5 * w + (f * v[0]) / v[2], 0.5 * h - (f * v[1]) / v[2]]; },
      f,
    };
  }
  let HEAD = [0, 0, 1]; // a light at the eye, beside the one from above
  function shade(rgba, n) {
    const k = 0.3 + 0.35 * Math.max(0, dot(n, LIGHT)) + 0.45 * Math.abs(dot(n, HEAD));
    return "rgba(" + Math.round(255 * rgba[0] * k) + "," + Math.round(255 * rgba[1] * k) + "," + Math.round(255 * rgba[2] * k) + "," + rgba[3] + ")";
  }
  const NEAR = 0.05;
  function drawScene() {
    const dpr = window.devicePixelRatio || 1;
    const w = canvas.clientWidth || 960, h = canvas.clientHeight || 540;
    if (canvas.width !== Math.round(w * dpr)) { canvas.width = Math.round(w * dpr); canvas.height = Math.round(h * dpr); }
    const g = canvas.getContext("2d");
    g.setTransform(dpr, 0, 0, dpr, 0, 0);
    g.fillStyle = "#f4f6f8"; g.fillRect(0, 0, w, h);
    const k = frameIndex(state.t);
    if (state.follow) {
      cam.target = [com[3 * k], com[3 * k + 1], 0.5 * com[3 * k + 2]];
    }
    const C = camera(w, h);
    HEAD = [-C.fwd[0], -C.fwd[1], -C.fwd[2]];
    const P = (p) => { const v = C.view(p); return v[2] > NEAR ? C.proj(v) : null; };
    function poly(pts, fill, stroke) {
      const q = pts.map(P);
      if (q.some((p) => p === null)) return;
      g.beginPath(); g.moveTo(q[0][0], q[0][1]);
      for (let i = 1; i < q.length; i++) g.lineTo(q[i][0], q[i][1]);
      g.closePath();
      if (fill) { g.fillStyle = fill; g.fill(); }
      if (stroke) { g.strokeStyle = stroke; g.stroke(); }
    }
    function seg(a, b, color, width) {
      let va = C.view(a), vb = C.view(b);
      if (va[2] <= NEAR && vb[2] <= NEAR) return;
      if (va[2] <= NEAR || vb[2] <= NEAR) { // clip at the near plane
        const s = (NEAR - va[2]) / (vb[2] - va[2]);
        const m = [va[0] + s * (vb[0] - va[0]), va[1] + s * (vb[1] - va[1]), NEAR];
        if (va[2] <= NEAR) va = m; else vb = m;
      }
      const pa = C.proj(va), pb = C.proj(vb);
      g.strokeStyle = color; g.lineWidth = width || 1;
      g.beginPath(); g.moveTo(pa[0], pa[1]); g.lineTo(pb[0], pb[1]); g.stroke();
    }
    function arrow(a, b, color, width) {
      seg(a, b, color, width);
      const pa = P(a), pb = P(b);
      if (!pa || !pb) return;
      const dx = pb[0] - pa[0], dy = pb[1] - pa[1], L = Math.hypot(dx, dy);
      if (L < 2) return;
      const ux = dx / L, uy = dy / L, s = Math.min(10, 0.4 * L);
      g.fillStyle = color; g.beginPath(); g.moveTo(pb[0], pb[1]);
      g.lineTo(pb[0] - s * ux + 0.5 * s * uy, pb[1] - s * uy - 0.5 * s * ux);
      g.lineTo(pb[0] - s * ux - 0.5 * s * uy, pb[1] - s * uy + 0.5 * s * ux);
      g.closePath(); g.fill();
    }
    function dot3(p, r, color) {
      const q = P(p); if (!q) return;
      g.fillStyle = color; g.beginPath(); g.arc(q[0], q[1], r, 0, 2 * Math.PI); g.fill();
      g.strokeStyle = "#fff"; g.lineWidth = 1; g.stroke();
    }
    // ground grid around the target
    const gx = Math.round(cam.target[0] / 0.25) * 0.25, gy = Math.round(cam.target[1] / 0.25) * 0.25;
    for (let i = -12; i <= 12; i++) {
      const c = i % 4 === 0 ? "#c9ced3" : "#e1e4e7";
      seg([gx + 0.25 * i, gy - 3, 0], [gx + 0.25 * i, gy + 3, 0], c, 1);
      seg([gx - 3, gy + 0.25 * i, 0], [gx + 3, gy + 0.25 * i, 0], c, 1);
    }
    g.lineWidth = 1;
    for (const fs of SC.footsteps) {
      const c = fs.side === "left" ? "rgba(31,119,180," : "rgba(214,39,40,";
      poly(fs.corners.map((p) => [p[0], p[1], 0.001]), c + "0.10)", c + "0.45)");
    }
    const sp = SC.support[k];
    if (sp && sp.length) { g.lineWidth = 2; poly(sp.map((p) => [p[0], p[1], 0.002]), "rgba(44,160,44,.30)", "rgba(44,160,44,.9)"); }
    // robot: faces sorted back to front
    const faces = [];
    if (poses) {
      const base = k * NS * 12;
      for (let s = 0; s < NS; s++) {
        const o = base + 12 * s, R = poses.subarray(o, o + 9), p = [poses[o + 9], poses[o + 10], poses[o + 11]];
        const L = (x, y, z) => [p[0] + R[0] * x + R[1] * y + R[2] * z, p[1] + R[3] * x + R[4] * y + R[5] * z, p[2] + R[6] * x + R[7] * y + R[8] * z];
        const N = (x, y, z) => [R[0] * x + R[1] * y + R[2] * z, R[3] * x + R[4] * y + R[5] * z, R[6] * x + R[7] * y + R[8] * z];
        const sh = shapes[s], sz = sh.size, col = sh.rgba;
        const addFace = (pts, n) => {
          const c = [0, 0, 0];
          for (const q of pts) { c[0] += q[0] / pts.length; c[1] += q[1] / pts.length; c[2] += q[2] / pts.length; }
          if (dot(n, sub(c, C.eye)) >= 0) return; // back face
          faces.push({ pts, depth: C.view(c)[2], color: shade(col, norm3(n)) });
        };
        if (sh.kind === "box") {
          const V = BOX_V.map((v) => L(0.5 * sz[0] * v[0], 0.5 * sz[1] * v[1], 0.5 * sz[2] * v[2]));
          for (const fc of BOX_F) {
            const a = BOX_V[fc[0]], b = BOX_V[fc[2]];
            const n = N((a[0] + b[0]) / 2, (a[1] + b[1]) / 2, (a[2] + b[2]) / 2);
            addFace(fc.map((i) => V[i]), n);
          }
        } else if (sh.kind === "sphere") {
          faces.push({ sphere: true, c: p, r: sz[0], depth: C.view(p)[2], color: col });
        } else { // cylinder, capsule: radius, length along local z
          const r = sz[0], hl = 0.5 * sz[1];
          const top = CIRCLE.map((q) => L(r * q[0], r * q[1], hl)), bot = CIRCLE.map((q) => L(r * q[0], r * q[1], -hl));
          for (let i = 0; i < NC; i++) {
            const j = (i + 1) % NC, a = CIRCLE[i], b = CIRCLE[j];
            addFace([bot[i], bot[j], top[j], top[i]], N(a[0] + b[0], a[1] + b[1], 0));
          }
          if (sh.kind === "capsule") {
            for (const z of [hl, -hl]) { const c = L(0, 0, z); faces.push({ sphere: true, c, r, depth: C.view(c)[2], color: col }); }
          } else {
            addFace(top, N(0, 0, 1)); addFace(bot.slice().reverse(), N(0, 0, -1));
          }
        }
      }
    }
    faces.sort((a, b) => b.depth - a.depth);
    g.lineJoin = "round";
    for (const fc of faces) {
      if (fc.depth <= NEAR) continue;
      if (fc.sphere) {
        const q = C.proj(C.view(fc.c)), rr = (C.f * fc.r) / fc.depth;
        const grad = g.createRadialGradient(q[0] - 0.35 * rr, q[1] - 0.35 * rr, 0.1 * rr, q[0], q[1], rr);
        grad.addColorStop(0, shade(fc.color, LIGHT)); grad.addColorStop(1, shade(fc.color, [0, 0, -1]));
        g.fillStyle = grad; g.beginPath(); g.arc(q[0], q[1], rr, 0, 2 * Math.PI); g.fill();
      } else {
        g.lineWidth = 0.6;
        poly(fc.pts, fc.color, fc.color);
      }
    }
    // overlays: drawn over the robot so that they stay visible
    const c3 = [com[3 * k], com[3 * k + 1], com[3 * k + 2]];
    g.setLineDash([4, 3]); seg(c3, [c3[0], c3[1], 0], "#ff7f0e", 1.5); g.setLineDash([]);
    dot3([c3[0], c3[1], 0], 4, "#ff7f0e");
    dot3(c3, 7, "#ff7f0e");
    dot3([zref[2 * k], zref[2 * k + 1], 0], 6, "#2ca02c");
    if (isFinite(zmp[2 * k])) dot3([zmp[2 * k], zmp[2 * k + 1], 0], 5, "#d62728");
    for (let s = 0; s < 2; s++) {
      const fz = forces[2 * k + s];
      if (!(fz > 1)) continue;
      const o = 8 * k + 4 * s, base = [feet[o], feet[o + 1], feet[o + 2]];
      arrow(base, [base[0], base[1], base[2] + (0.5 * fz) / SC.weight], "#555", 2.5);
    }
    for (const pu of SC.pushes) {
      if (state.t < pu.t0 || state.t >= pu.t1) continue;
      const L = 0.03 * pu.impulse, e = [c3[0] - L * pu.dir[0], c3[1] - L * pu.dir[1], c3[2]];
      arrow(e, c3, "#e377c2", 4);
    }
    g.fillStyle = "#333"; g.font = "13px sans-serif"; g.textAlign = "left"; g.textBaseline = "top";
    g.fillText("t = " + state.t.toFixed(3) + " s", 10, 8);
  }
  // orbit / zoom
  let orbit = null;
  canvas.addEventListener("pointerdown", (e) => { orbit = [e.clientX, e.clientY]; canvas.setPointerCapture(e.pointerId); });
  canvas.addEventListener("pointerup", () => { orbit = null; });
  canvas.addEventListener("pointermove", (e) => {
    if (!orbit) return;
    cam.az -= 0.008 * (e.clientX - orbit[0]);
    cam.el = Math.min(1.45, Math.max(0.03, cam.el + 0.008 * (e.clientY - orbit[1])));
    orbit = [e.clientX, e.clientY];
    drawScene();
  });
  canvas.addEventListener("wheel", (e) => {
    e.preventDefault();
    cam.dist = Math.min(20, Math.max(0.5, cam.dist * Math.exp(e.deltaY * 0.001)));
    drawScene();
  }, { passive: false });
  state.listeners.push(drawScene);

  // ---------------------------------------------------------------- timeline
  const slider = document.getElementById("time"), label = document.getElementById("tlabel");
  const play = document.getElementById("play");
  slider.addEventListener("input", () => setTime(t0 + (slider.value / 1000) * (t1 - t0)));
  state.listeners.push((t) => {
    label.textContent = t.toFixed(3) + " s";
    if (document.activeElement !== slider) slider.value = Math.round((1000 * (t - t0)) / (t1 - t0 || 1));
  });
  document.getElementById("speed").addEventListener("change", (e) => { state.speed = +e.target.value; });
  document.getElementById("follow").addEventListener("change", (e) => { state.follow = e.target.checked; drawScene(); });
  let last = null;
  function tick(now) {
    if (!state.playing) return;
    if (last !== null) {
      let t = state.t + (state.speed * (now - last)) / 1000;
      if (t > t1) t = t0;
      setTime(t);
    }
    last = now;
    requestAnimationFrame(tick);
  }
  play.addEventListener("click", () => {
    state.playing = !state.playing;
    play.textContent = state.playing ? "Pause" : "Play";
    last = null;
    if (state.playing) requestAnimationFrame(tick);
  });
  window.addEventListener("resize", drawScene);
  setTime(t0);
})();
