// sdmp 3-D view: draws the data that src/report/view.rs computed (stick-figure points per
// frame from the arm's forward kinematics, joint angles and velocities, the target, a
// flying ball's centre per frame, a strike's racket normal at the hit, the tip paths).
// Written for this page, no library. The projection is the one documented in
// src/report/view.rs (orthographic, z up):
//   right = (-sin yaw, cos yaw, 0), up = (-sin pitch cos yaw, -sin pitch sin yaw, cos pitch)
//   px = W/2 + scale (p - c).right,  py = H/2 - scale (p - c).up
(function () {
  "use strict";
  var DATA = JSON.parse(document.getElementById("sdmp-data").textContent);
  var COLOR = {
    tip: "#e6007e", // the tip marker: no other drawing in the 3-D view has this colour (tests look for it)
    path: "#1f5fbf",
    arm: "#3a3a3a",
    joint: "#f0a020",
    base: "#000000",
    demo: "rgba(120,120,120,0.45)",
    top: "#e08a00",
    hit: "#000000",
    ball: "rgba(40,160,70,0.22)",
    ballEdge: "#2a8a45",
    box: "rgba(200,70,40,0.18)",
    boxEdge: "#b04020",
    normal: "#6a1b9a", // the racket's normal at the hit
    wanted: "#00897b", // the wanted normal
    swing: "#0a9396", // a gait's measured swing samples on the toe path
    ground: "#8d6e63",
    unmeasured: "rgba(0,0,0,0.06)", // a gait's first cycle (rolled out, not measured)
  };
  var JOINT_COLORS = ["#1f77b4", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#17becf",
    "#bcbd22", "#7f7f7f", "#ff7f0e", "#393b79", "#637939", "#843c39"];

  var scene = document.getElementById("scene");
  var curves = document.getElementById("curves");
  var slider = document.getElementById("time");
  var clock = document.getElementById("clock");
  var playBtn = document.getElementById("play");
  var speedSel = document.getElementById("speed");
  var pick = document.getElementById("pick");
  var showDemos = document.getElementById("show-demos");
  var showTop = document.getElementById("show-top");

  var S = {
    ti: 0, t: 0, frame: 0, playing: true, speed: parseFloat(speedSel.value),
    yaw: -Math.PI / 2 + 0.6, pitch: 0.3, scale: 300, center: [0, 0, 0],
    tipPx: [0, 0], ballPx: null, drawn: 0,
  };

  function cur() { return DATA.targets[S.ti]; }
  // A gait's cycle (1-based) at time t, null for a discrete motion.
  function cycleAt(tg, t) {
    if (!tg.cycle) { return null; }
    var k = Math.floor(t / tg.cycle.period + 1e-9) + 1;
    return Math.max(1, Math.min(k, Math.ceil(tg.cycle.count - 1e-9)));
  }
  function cycleText(tg, t) {
    var c = cycleAt(tg, t);
    return c === null ? "" : " · cycle " + c + " of " + fmt(tg.cycle.count, 0);
  }
  function duration(tg) { return tg.times[tg.times.length - 1]; }

  // ---- numbers -------------------------------------------------------------------
  function fmt(x, dec) {
    var e = 0.5 * Math.pow(10, -dec);
    if (Math.abs(x) < e) { x = 0; }
    return x.toFixed(dec);
  }

  // ---- canvas set-up (device-pixel aware; drawing in CSS pixels) --------------------
  function setup(canvas) {
    var w = canvas.width, h = canvas.height;
    if (!canvas.dataset.css) {
      canvas.dataset.css = w + "x" + h;
      canvas.style.width = w + "px";
      canvas.style.height = h + "px";
    }
    var css = canvas.dataset.css.split("x");
    var cw = +css[0], ch = +css[1];
    var dpr = window.devicePixelRatio || 1;
    if (canvas.width !== Math.round(cw * dpr)) {
      canvas.width = Math.round(cw * dpr);
      canvas.height = Math.round(ch * dpr);
    }
    var ctx = canvas.getContext("2d");
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    return { ctx: ctx, w: cw, h: ch };
  }

  // ---- projection ------------------------------------------------------------------
  function project(p, W, H) {
    var sy = Math.sin(S.yaw), cy = Math.cos(S.yaw);
    var sp = Math.sin(S.pitch), cp = Math.cos(S.pitch);
    var dx = p[0] - S.center[0], dy = p[1] - S.center[1], dz = p[2] - S.center[2];
    var right = -sy * dx + cy * dy;
    var up = -sp * cy * dx - sp * sy * dy + cp * dz;
    return [W / 2 + S.scale * right, H / 2 - S.scale * up];
  }
  function pt(arr, i) { return [arr[3 * i], arr[3 * i + 1], arr[3 * i + 2]]; }

  // Centre and scale that fit every point of the target into the canvas.
  function fit() {
    var tg = cur();
    var lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
    function add(p) { for (var i = 0; i < 3; i++) { lo[i] = Math.min(lo[i], p[i]); hi[i] = Math.max(hi[i], p[i]); } }
    for (var i = 0; i < tg.points.length / 3; i++) { add(pt(tg.points, i)); }
    var T = tg.target;
    if (T.kind === "ball") {
      var cs = T.track ? T.track.filter(function (c) { return c; }) : [T.center];
      cs.forEach(function (c) {
        add([c[0] - T.radius, c[1] - T.radius, c[2] - T.radius]);
        add([c[0] + T.radius, c[1] + T.radius, c[2] + T.radius]);
      });
    } else {
      add([T.min[0], T.min[1], T.floor]);
      add([T.max[0], T.max[1], T.height + T.margin]);
      if (T.ground) { add([T.ground[0], 0, 0]); add([T.ground[1], 0, 0]); }
    }
    S.center = [(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, (lo[2] + hi[2]) / 2];
    var diag = Math.sqrt(Math.pow(hi[0] - lo[0], 2) + Math.pow(hi[1] - lo[1], 2) + Math.pow(hi[2] - lo[2], 2));
    var css = scene.dataset.css ? scene.dataset.css.split("x") : [scene.width, scene.height];
    S.scale = 0.85 * Math.min(+css[0], +css[1]) / Math.max(diag, 1e-3);
  }

  // Nearest frame to time t (times increase).
  function frameAt(tg, t) {
    var ts = tg.times, a = 0, b = ts.length - 1;
    while (b - a > 1) { var m = (a + b) >> 1; if (ts[m] <= t) { a = m; } else { b = m; } }
    return (Math.abs(ts[b] - t) < Math.abs(t - ts[a])) ? b : a;
  }

  // ---- the 3-D scene ---------------------------------------------------------------
  function polyline(ctx, arr, W, H, count, stride, offset) {
    ctx.beginPath();
    for (var i = 0; i < count; i++) {
      var q = project(pt(arr, i * stride + offset), W, H);
      if (i === 0) { ctx.moveTo(q[0], q[1]); } else { ctx.lineTo(q[0], q[1]); }
    }
    ctx.stroke();
  }
  function segment(ctx, a, b, W, H) {
    var p = project(a, W, H), q = project(b, W, H);
    ctx.beginPath(); ctx.moveTo(p[0], p[1]); ctx.lineTo(q[0], q[1]); ctx.stroke();
  }

  function drawAxes(ctx, W, H) {
    var o = [0, 0, 0], L = 0.1;
    var axes = [[[L, 0, 0], "#c44", "x"], [[0, L, 0], "#4a4", "y"], [[0, 0, L], "#44c", "z"]];
    ctx.lineWidth = 1.5; ctx.font = "11px sans-serif";
    axes.forEach(function (a) {
      ctx.strokeStyle = a[1]; ctx.fillStyle = a[1];
      segment(ctx, o, a[0], W, H);
      var q = project(a[0], W, H);
      ctx.fillText(a[2], q[0] + 3, q[1] - 3);
    });
  }

  // A flying ball's track: a thin dashed polyline through its centres (gaps where a
  // predicted track has none).
  function drawTrack(ctx, T, W, H) {
    ctx.strokeStyle = COLOR.ballEdge; ctx.lineWidth = 1; ctx.setLineDash([5, 4]);
    ctx.beginPath();
    var open = false;
    T.track.forEach(function (c) {
      if (!c) { open = false; return; }
      var q = project(c, W, H);
      if (open) { ctx.lineTo(q[0], q[1]); } else { ctx.moveTo(q[0], q[1]); open = true; }
    });
    ctx.stroke(); ctx.setLineDash([]);
  }

  function drawTarget(ctx, T, W, H) {
    S.ballPx = null;
    if (T.kind === "ball") {
      var centre = T.center;
      if (T.track) {
        drawTrack(ctx, T, W, H);
        centre = T.track[S.frame];
        if (!centre) { return; }
      }
      var c = project(centre, W, H);
      S.ballPx = c;
      ctx.fillStyle = COLOR.ball; ctx.strokeStyle = COLOR.ballEdge; ctx.lineWidth = 1.5;
      ctx.beginPath(); ctx.arc(c[0], c[1], Math.max(T.radius * S.scale, 1.5), 0, 2 * Math.PI);
      ctx.fill(); ctx.stroke();
      ctx.fillStyle = COLOR.ballEdge; ctx.font = "11px sans-serif";
      ctx.fillText("ball r = " + fmt(T.radius * 1000, 1) + " mm", c[0] + T.radius * S.scale + 4, c[1]);
      return;
    }
    if (T.ground) {
      ctx.strokeStyle = COLOR.ground; ctx.lineWidth = 2;
      segment(ctx, [T.ground[0], 0, 0], [T.ground[1], 0, 0], W, H);
    }
    var x = [T.min[0], T.max[0]], y = [T.min[1], T.max[1]], z = [T.floor, T.height];
    var foot = [[x[0], y[0], z[0]], [x[1], y[0], z[0]], [x[1], y[1], z[0]], [x[0], y[1], z[0]]];
    ctx.fillStyle = COLOR.box;
    ctx.beginPath();
    foot.forEach(function (p, i) { var q = project(p, W, H); if (i) { ctx.lineTo(q[0], q[1]); } else { ctx.moveTo(q[0], q[1]); } });
    ctx.closePath(); ctx.fill();
    ctx.strokeStyle = COLOR.boxEdge; ctx.lineWidth = 1.2;
    for (var i = 0; i < 4; i++) {
      var a = foot[i], b = foot[(i + 1) % 4];
      segment(ctx, a, b, W, H);
      segment(ctx, [a[0], a[1], z[1]], [b[0], b[1], z[1]], W, H);
      segment(ctx, a, [a[0], a[1], z[1]], W, H);
    }
    ctx.setLineDash([4, 4]);
    for (var k = 0; k < 4; k++) {
      var m = foot[k], n = foot[(k + 1) % 4], zm = z[1] + T.margin;
      segment(ctx, [m[0], m[1], zm], [n[0], n[1], zm], W, H);
    }
    ctx.setLineDash([]);
  }

  // An arrow from a along the unit vector d, len metres, head in screen space.
  function arrow(ctx, a, d, len, color, W, H) {
    var b = [a[0] + len * d[0], a[1] + len * d[1], a[2] + len * d[2]];
    var p = project(a, W, H), q = project(b, W, H);
    ctx.strokeStyle = color; ctx.fillStyle = color; ctx.lineWidth = 2.5;
    ctx.beginPath(); ctx.moveTo(p[0], p[1]); ctx.lineTo(q[0], q[1]); ctx.stroke();
    var dx = q[0] - p[0], dy = q[1] - p[1], L = Math.hypot(dx, dy);
    if (L < 1e-6) { return; }
    var ux = dx / L, uy = dy / L, hl = Math.min(10, 0.6 * L), hw = 0.5 * hl;
    ctx.beginPath(); ctx.moveTo(q[0], q[1]);
    ctx.lineTo(q[0] - hl * ux - hw * uy, q[1] - hl * uy + hw * ux);
    ctx.lineTo(q[0] - hl * ux + hw * uy, q[1] - hl * uy - hw * ux);
    ctx.closePath(); ctx.fill();
  }

  // A strike's hit: the ball there (dashed outline, centre crossed), the racket's
  // normal from the tip then, and the wanted normal.
  function drawStrike(ctx, st, radius, W, H) {
    if (st.ball) {
      var c = project(st.ball, W, H), r = Math.max(radius * S.scale, 3);
      ctx.strokeStyle = COLOR.ballEdge; ctx.lineWidth = 1.2; ctx.setLineDash([2, 2]);
      ctx.beginPath(); ctx.arc(c[0], c[1], r, 0, 2 * Math.PI); ctx.stroke(); ctx.setLineDash([]);
      ctx.beginPath(); ctx.moveTo(c[0] - 4, c[1] - 4); ctx.lineTo(c[0] + 4, c[1] + 4);
      ctx.moveTo(c[0] - 4, c[1] + 4); ctx.lineTo(c[0] + 4, c[1] - 4); ctx.stroke();
    }
    if (st.wanted) { arrow(ctx, st.tip, st.wanted, 0.1, COLOR.wanted, W, H); }
    arrow(ctx, st.tip, st.normal, 0.1, COLOR.normal, W, H);
  }

  function drawScene() {
    var g = setup(scene), ctx = g.ctx, W = g.w, H = g.h;
    var tg = cur(), P = tg.pointCount, nf = tg.times.length;
    ctx.clearRect(0, 0, W, H);
    drawAxes(ctx, W, H);
    drawTarget(ctx, tg.target, W, H);
    ctx.lineWidth = 1;
    if (showDemos.checked) {
      ctx.strokeStyle = COLOR.demo;
      tg.demos.forEach(function (d) { polyline(ctx, d, W, H, d.length / 3, 1, 0); });
    }
    if (showTop.checked) {
      ctx.strokeStyle = COLOR.top; ctx.lineWidth = 1.5; ctx.setLineDash([6, 3]);
      tg.top.forEach(function (c) { polyline(ctx, c.tip, W, H, c.tip.length / 3, 1, 0); });
      ctx.setLineDash([]);
    }
    // the tip path: the last point of every frame
    ctx.strokeStyle = COLOR.path; ctx.lineWidth = 2;
    polyline(ctx, tg.points, W, H, nf, P, P - 1);
    // a gait's measured swings: those stretches of the toe path, thicker
    if (tg.swing) {
      ctx.strokeStyle = COLOR.swing; ctx.lineWidth = 4;
      for (var s = 1; s < nf; s++) {
        if (tg.swing[s] && tg.swing[s - 1]) {
          segment(ctx, pt(tg.points, (s - 1) * P + P - 1), pt(tg.points, s * P + P - 1), W, H);
        }
      }
    }
    // the closest approach, and the forearm there
    if (tg.hit) {
      var h = project(tg.hit.point, W, H);
      ctx.strokeStyle = COLOR.hit; ctx.lineWidth = 1.5;
      ctx.setLineDash([3, 3]); segment(ctx, tg.hit.elbow, tg.hit.point, W, H); ctx.setLineDash([]);
      ctx.beginPath(); ctx.arc(h[0], h[1], 9, 0, 2 * Math.PI); ctx.stroke();
      ctx.beginPath(); ctx.moveTo(h[0] - 12, h[1]); ctx.lineTo(h[0] + 12, h[1]);
      ctx.moveTo(h[0], h[1] - 12); ctx.lineTo(h[0], h[1] + 12); ctx.stroke();
      if (tg.hit.strike) { drawStrike(ctx, tg.hit.strike, tg.target.radius, W, H); }
    }
    // the arm at the current frame
    var f = S.frame, base = f * P;
    ctx.strokeStyle = COLOR.arm; ctx.lineWidth = 5; ctx.lineCap = "round"; ctx.lineJoin = "round";
    if (tg.heel && P >= 3) {
      // a leg: the base frame is on the ground under the hip (a treadmill frame); the
      // hip's support is drawn thin and dashed, the leg from the hip on
      ctx.lineWidth = 1; ctx.setLineDash([4, 4]);
      segment(ctx, pt(tg.points, base), pt(tg.points, base + 1), W, H);
      ctx.setLineDash([]); ctx.lineWidth = 5;
      polyline(ctx, tg.points, W, H, P - 1, 1, base + 1);
    } else {
      polyline(ctx, tg.points, W, H, P, 1, base);
    }
    ctx.lineCap = "butt";
    for (var j = 0; j < P - 1; j++) {
      var q = project(pt(tg.points, base + j), W, H);
      ctx.fillStyle = j === 0 ? COLOR.base : COLOR.joint;
      ctx.beginPath();
      if (j === 0) { ctx.rect(q[0] - 5, q[1] - 5, 10, 10); } else { ctx.arc(q[0], q[1], 4.5, 0, 2 * Math.PI); }
      ctx.fill();
    }
    // a leg's foot: the triangle ankle, heel, toe
    if (tg.heel && P >= 2) {
      ctx.strokeStyle = COLOR.arm; ctx.lineWidth = 3;
      var ankle = pt(tg.points, base + P - 2), heel = pt(tg.heel, f), toe = pt(tg.points, base + P - 1);
      segment(ctx, ankle, heel, W, H); segment(ctx, heel, toe, W, H);
    }
    var tip = project(pt(tg.points, base + P - 1), W, H);
    ctx.fillStyle = COLOR.tip;
    ctx.beginPath(); ctx.arc(tip[0], tip[1], 6, 0, 2 * Math.PI); ctx.fill();
    S.tipPx = tip;
    ctx.fillStyle = "#333"; ctx.font = "12px sans-serif";
    ctx.textAlign = "right";
    ctx.fillText("t = " + fmt(tg.times[f], 3) + " s" + cycleText(tg, tg.times[f]) +
      (tg.swing && tg.swing[f] ? " · swing" : ""), W - 10, H - 10);
    ctx.textAlign = "left";
  }

  // ---- joint curves ------------------------------------------------------------------
  function drawCurves() {
    var g = setup(curves), ctx = g.ctx, W = g.w, H = g.h;
    var tg = cur(), D = DATA.arm.joints.length, nf = tg.times.length, T = duration(tg);
    ctx.clearRect(0, 0, W, H);
    var left = 62, right = 170, gap = 28, top = 18;
    var ph = (H - top - gap - 26) / 2, pw = W - left - right;
    var panels = [["joint angle (rad)", tg.q, top], ["joint velocity (rad/s)", tg.qd, top + ph + gap]];
    ctx.font = "11px sans-serif";
    panels.forEach(function (pn) {
      var arr = pn[1], y0 = pn[2], lo = Infinity, hi = -Infinity;
      for (var i = 0; i < arr.length; i++) { lo = Math.min(lo, arr[i]); hi = Math.max(hi, arr[i]); }
      if (!(hi > lo)) { hi = lo + 1; }
      var pad = 0.05 * (hi - lo); lo -= pad; hi += pad;
      var X = function (t) { return left + pw * t / T; };
      var Y = function (v) { return y0 + ph * (hi - v) / (hi - lo); };
      if (tg.cycle) {
        ctx.fillStyle = COLOR.unmeasured;
        ctx.fillRect(left, y0, X(tg.cycle.measuredFrom) - left, ph);
        ctx.strokeStyle = "#999"; ctx.setLineDash([2, 4]);
        for (var c = tg.cycle.period; c < T - 1e-9; c += tg.cycle.period) {
          ctx.beginPath(); ctx.moveTo(X(c), y0); ctx.lineTo(X(c), y0 + ph); ctx.stroke();
        }
        ctx.setLineDash([]);
      }
      ctx.strokeStyle = "#bbb"; ctx.lineWidth = 1; ctx.strokeRect(left, y0, pw, ph);
      ctx.fillStyle = "#333"; ctx.textAlign = "left"; ctx.fillText(pn[0], left + 4, y0 - 5);
      ctx.textAlign = "right";
      [lo + pad, (lo + hi) / 2, hi - pad].forEach(function (v) {
        ctx.fillText(fmt(v, 2), left - 5, Y(v) + 4);
        ctx.strokeStyle = "#eee"; ctx.beginPath(); ctx.moveTo(left, Y(v)); ctx.lineTo(left + pw, Y(v)); ctx.stroke();
      });
      if (lo < 0 && hi > 0) {
        ctx.strokeStyle = "#ccc"; ctx.beginPath(); ctx.moveTo(left, Y(0)); ctx.lineTo(left + pw, Y(0)); ctx.stroke();
      }
      for (var d = 0; d < D; d++) {
        ctx.strokeStyle = JOINT_COLORS[d % JOINT_COLORS.length]; ctx.lineWidth = 1.5;
        ctx.beginPath();
        for (var k = 0; k < nf; k++) {
          var x = X(tg.times[k]), y = Y(arr[k * D + d]);
          if (k === 0) { ctx.moveTo(x, y); } else { ctx.lineTo(x, y); }
        }
        ctx.stroke();
      }
      if (tg.hit) {
        ctx.strokeStyle = "#000"; ctx.setLineDash([3, 3]);
        ctx.beginPath(); ctx.moveTo(X(tg.hit.time), y0); ctx.lineTo(X(tg.hit.time), y0 + ph); ctx.stroke();
        ctx.setLineDash([]);
      }
      ctx.strokeStyle = COLOR.tip; ctx.lineWidth = 1;
      ctx.beginPath(); ctx.moveTo(X(S.t), y0); ctx.lineTo(X(S.t), y0 + ph); ctx.stroke();
      ctx.textAlign = "center"; ctx.fillStyle = "#333";
      [0, T / 2, T].forEach(function (t) { ctx.fillText(fmt(t, 2), X(t), y0 + ph + 13); });
    });
    ctx.textAlign = "left";
    ctx.fillText(tg.cycle ? "time (s); dashed: lowest pass over the obstacle; dotted: cycles; shaded: the first cycle (not measured)"
      : "time (s); dashed: closest approach", left, H - 4);
    for (var d2 = 0; d2 < D; d2++) {
      var ly = top + 8 + d2 * 16;
      ctx.strokeStyle = JOINT_COLORS[d2 % JOINT_COLORS.length]; ctx.lineWidth = 3;
      ctx.beginPath(); ctx.moveTo(W - right + 12, ly); ctx.lineTo(W - right + 32, ly); ctx.stroke();
      ctx.fillStyle = "#333"; ctx.fillText(DATA.arm.joints[d2], W - right + 38, ly + 4);
    }
  }

  // ---- panel and legend ----------------------------------------------------------------
  function text(el, s) { el.textContent = s; return el; }
  function fillPanel() {
    var tg = cur(), table = document.getElementById("measures");
    table.innerHTML = "";
    tg.measures.forEach(function (row) {
      var tr = document.createElement("tr");
      tr.appendChild(text(document.createElement("td"), row[0]));
      tr.appendChild(text(document.createElement("td"), row[1]));
      table.appendChild(tr);
    });
    var legend = document.getElementById("legend");
    legend.innerHTML = "";
    var step = tg.target.kind === "step";
    var items = step ? [[COLOR.arm, "leg (" + DATA.arm.name + ", every link; foot: ankle, heel, toe; dashed: the hip's fixed support)"], [COLOR.joint, "joints"],
      [COLOR.tip, "toe"], [COLOR.path, "toe path"], [COLOR.swing, "measured swings"], [COLOR.hit, "lowest pass over the obstacle, knee there"],
      [COLOR.boxEdge, "obstacle to step over (across the walking plane: drawing only), margin"], [COLOR.ground, "ground"],
      [COLOR.demo, "demonstrations' toe paths (same period)"]]
      : [[COLOR.arm, "arm (" + DATA.arm.name + ", every link)"], [COLOR.joint, "joints"],
      [COLOR.tip, "tip"], [COLOR.path, "tip path"], [COLOR.hit, "closest approach, forearm there"],
      [tg.target.kind === "ball" ? COLOR.ballEdge : COLOR.boxEdge, tg.target.kind === "ball" ? "ball" : "obstacle box, footprint, margin"],
      [COLOR.demo, "demonstrations' tip paths"]];
    if (tg.target.track) { items.push([COLOR.ballEdge, "ball's track (dashed), the ball at the hit (crossed)"]); }
    var st = tg.hit && tg.hit.strike;
    if (st) {
      items.push([COLOR.normal, "racket normal at the hit (10 cm)"]);
      if (st.wanted) { items.push([COLOR.wanted, "wanted normal (within " + st.tolerance + "°)"]); }
    }
    if (tg.top.length) { items.push([COLOR.top, "top candidates (" + tg.top.length + ")"]); }
    items.forEach(function (it) {
      var div = document.createElement("div"), sw = document.createElement("i");
      sw.style.background = it[0];
      div.appendChild(sw); div.appendChild(document.createTextNode(it[1]));
      legend.appendChild(div);
    });
    slider.max = String(duration(tg));
    slider.step = "any";
  }

  // ---- time, playback --------------------------------------------------------------------
  function seek(t) {
    var tg = cur(), T = duration(tg);
    S.t = Math.min(Math.max(t, 0), T);
    S.frame = frameAt(tg, S.t);
  }
  function setPlaying(on) { S.playing = on; playBtn.textContent = on ? "Pause" : "Play"; }
  function render() {
    drawScene(); drawCurves();
    if (document.activeElement !== slider) { slider.value = String(S.t); }
    clock.textContent = fmt(S.t, 3) + " s" + cycleText(cur(), S.t);
    S.drawn++;
  }
  var last = null;
  function tick(now) {
    if (last !== null && S.playing) {
      var T = duration(cur()), t = S.t + (now - last) / 1000 * S.speed;
      if (t > T) { t = 0; }
      seek(t);
    }
    last = now;
    render();
    window.requestAnimationFrame(tick);
  }

  // ---- input -------------------------------------------------------------------------------
  playBtn.addEventListener("click", function () { setPlaying(!S.playing); });
  slider.addEventListener("input", function () { setPlaying(false); seek(parseFloat(slider.value)); render(); });
  speedSel.addEventListener("change", function () { S.speed = parseFloat(speedSel.value); });
  showDemos.addEventListener("change", render);
  showTop.addEventListener("change", render);
  var VIEWS = { front: [0, 0], side: [-Math.PI / 2, 0], top: [-Math.PI / 2, Math.PI / 2] };
  function setView(name) { var v = VIEWS[name]; if (v) { S.yaw = v[0]; S.pitch = v[1]; render(); } }
  Array.prototype.forEach.call(document.querySelectorAll("[data-view]"), function (b) {
    b.addEventListener("click", function () { setView(b.dataset.view); });
  });
  function select(i) {
    if (i < 0 || i >= DATA.targets.length) { return; }
    S.ti = i; pick.value = String(i);
    // a planar gait is seen from the side, a little from above
    if (cur().target.kind === "step") { S.yaw = -Math.PI / 2 + 0.3; S.pitch = 0.15; }
    fillPanel(); fit(); seek(0); render();
  }
  DATA.targets.forEach(function (tg, i) {
    var o = document.createElement("option"); o.value = String(i); o.textContent = tg.label; pick.appendChild(o);
  });
  if (DATA.targets.length < 2) { document.getElementById("pick-wrap").style.display = "none"; }
  pick.addEventListener("change", function () { select(parseInt(pick.value, 10)); });

  var pointers = {};
  function pinchDist() {
    var ks = Object.keys(pointers);
    if (ks.length < 2) { return 0; }
    var a = pointers[ks[0]], b = pointers[ks[1]];
    return Math.hypot(a[0] - b[0], a[1] - b[1]);
  }
  scene.addEventListener("pointerdown", function (e) {
    pointers[e.pointerId] = [e.clientX, e.clientY];
    scene.setPointerCapture(e.pointerId);
  });
  scene.addEventListener("pointermove", function (e) {
    var p = pointers[e.pointerId];
    if (!p) { return; }
    var n = Object.keys(pointers).length;
    if (n === 1) {
      S.yaw -= (e.clientX - p[0]) * 0.01;
      S.pitch = Math.min(Math.PI / 2, Math.max(-Math.PI / 2, S.pitch + (e.clientY - p[1]) * 0.01));
      pointers[e.pointerId] = [e.clientX, e.clientY];
    } else {
      var before = pinchDist();
      pointers[e.pointerId] = [e.clientX, e.clientY];
      var after = pinchDist();
      if (before > 0 && after > 0) { S.scale *= after / before; }
    }
  });
  function up(e) { delete pointers[e.pointerId]; }
  scene.addEventListener("pointerup", up);
  scene.addEventListener("pointercancel", up);
  scene.addEventListener("wheel", function (e) {
    e.preventDefault();
    S.scale *= Math.exp(-e.deltaY * 0.0015);
  }, { passive: false });

  // ---- what tests read ------------------------------------------------------------------------
  window.sdmpView = {
    state: function () {
      var css = scene.dataset.css.split("x");
      return {
        target: S.ti, targets: DATA.targets.length, t: S.t, frame: S.frame,
        frames: cur().times.length, playing: S.playing, speed: S.speed, drawn: S.drawn,
        cycle: cycleAt(cur(), S.t), swing: cur().swing ? cur().swing[S.frame] === 1 : null,
        camera: { yaw: S.yaw, pitch: S.pitch, scale: S.scale, center: S.center.slice(), width: +css[0], height: +css[1] },
        tipPx: S.tipPx.slice(), ballPx: S.ballPx ? S.ballPx.slice() : null, dpr: window.devicePixelRatio || 1, tipColor: COLOR.tip,
      };
    },
    seek: function (t) { setPlaying(false); seek(t); render(); },
    play: function () { setPlaying(true); },
    pause: function () { setPlaying(false); },
    setView: setView,
    select: select,
  };

  select(0);
  setPlaying(true);
  window.requestAnimationFrame(tick);
})();
