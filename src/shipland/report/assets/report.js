/* shipland report: the views of a run, a comparison or a campaign, drawn on 2-D canvases.
   Reads the JSON block #shipland-data; needs nothing else (no network, no library). */
(function () {
  "use strict";
  var D = JSON.parse(document.getElementById("shipland-data").textContent);
  var POINT_COLORS = ["#d62728", "#1f77b4", "#2ca02c", "#9467bd"];
  var RUN_COLORS = ["#d62728", "#1f77b4", "#2ca02c", "#9467bd", "#ff7f0e", "#17becf"];
  var AXIS_COLORS = ["#d62728", "#2ca02c", "#1f77b4"];
  var HLINE_DASH = [6, 4];  // a plot's horizontal reference lines (limits), and their legend

  function $(id) { return document.getElementById(id); }
  function finite(v) { return typeof v === "number" && isFinite(v); }
  function fmt(v, d) { return finite(v) ? v.toFixed(d) : "-"; }

  /* ---- small linear algebra (NED, rotation matrices as rows) ---- */
  function quatToR(q) {  // scalar first, body to inertial
    var w = q[0], x = q[1], y = q[2], z = q[3];
    return [[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]];
  }
  function eulerToR(e) {  // Rz(yaw) Ry(pitch) Rx(roll), ship to inertial
    var cr = Math.cos(e[0]), sr = Math.sin(e[0]), cp = Math.cos(e[1]), sp = Math.sin(e[1]);
    var cy = Math.cos(e[2]), sy = Math.sin(e[2]);
    return [[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr]];
  }
  function mul(R, v) {
    return [R[0][0] * v[0] + R[0][1] * v[1] + R[0][2] * v[2],
            R[1][0] * v[0] + R[1][1] * v[1] + R[1][2] * v[2],
            R[2][0] * v[0] + R[2][1] * v[1] + R[2][2] * v[2]];
  }
  function matmul(A, B) {
    var out = [[0, 0, 0], [0, 0, 0], [0, 0, 0]];
    for (var i = 0; i < 3; i++) for (var j = 0; j < 3; j++)
      for (var k = 0; k < 3; k++) out[i][j] += A[i][k] * B[k][j];
    return out;
  }
  function add(a, b) { return [a[0] + b[0], a[1] + b[1], a[2] + b[2]]; }
  function sub(a, b) { return [a[0] - b[0], a[1] - b[1], a[2] - b[2]]; }
  function scale(a, s) { return [a[0] * s, a[1] * s, a[2] * s]; }
  function dot(a, b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
  function cross(a, b) {
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
  }
  function unit(a) { var n = Math.sqrt(dot(a, a)) || 1; return scale(a, 1 / n); }
  function ok3(a) { return a && finite(a[0]) && finite(a[1]) && finite(a[2]); }

  /* index of the last sample at or before time T (0 before the first) */
  function indexAt(t, T) {
    var lo = 0, hi = t.length - 1;
    if (hi < 0) return -1;
    if (T >= t[hi]) return hi;
    while (hi - lo > 1) { var mid = (lo + hi) >> 1; if (t[mid] <= T) lo = mid; else hi = mid; }
    return t[hi] <= T ? hi : lo;
  }

  /* ---- 2-D plot with a cursor ---- */
  function niceTicks(lo, hi, n) {
    var span = hi - lo; if (!(span > 0)) return [lo];
    var step = Math.pow(10, Math.floor(Math.log10(span / n)));
    var err = span / n / step;
    if (err >= 7.5) step *= 10; else if (err >= 3.5) step *= 5; else if (err >= 1.5) step *= 2;
    var out = [];
    for (var v = Math.ceil(lo / step) * step; v <= hi + step * 1e-9; v += step)
      out.push(Math.abs(v) < step * 1e-9 ? 0 : v);
    return out;
  }
  function tickText(v) {
    var a = Math.abs(v);
    if (a === 0) return "0";
    if (a >= 1e4 || a < 1e-3) return v.toExponential(1);
    return String(Math.round(v * 1e6) / 1e6);
  }

  /* opts: lines [{x, y, color, label, dash, width}], hlines [{y, color, label}],
     vlines [{x, color}], xlabel, ylabel, title, zero (bool) */
  function Plot(canvas, opts) {
    this.canvas = canvas; this.opts = opts; this.ctx = canvas.getContext("2d");
    this.m = { l: 58, r: 12, t: 24, b: 36 };
    var xs = [], ys = [];
    opts.lines.forEach(function (L) {
      for (var i = 0; i < L.x.length; i++) {
        if (finite(L.x[i]) && finite(L.y[i])) { xs.push(L.x[i]); ys.push(L.y[i]); }
      }
    });
    (opts.hlines || []).forEach(function (h) { if (finite(h.y)) ys.push(h.y); });
    if (opts.zero) ys.push(0);
    function range(a) {
      var lo = Infinity, hi = -Infinity;
      a.forEach(function (v) { if (v < lo) lo = v; if (v > hi) hi = v; });
      if (!(hi > lo)) { lo = (finite(lo) ? lo : 0) - 1; hi = lo + 2; }
      return [lo, hi];
    }
    this.xr = opts.xrange || range(xs);
    var yr = range(ys), pad = 0.06 * (yr[1] - yr[0]);
    this.yr = [yr[0] - pad, yr[1] + pad];
    this.base = document.createElement("canvas");
    this.base.width = canvas.width; this.base.height = canvas.height;
    this.drawBase();
  }
  Plot.prototype.px = function (x) {
    var w = this.canvas.width - this.m.l - this.m.r;
    return this.m.l + (x - this.xr[0]) / (this.xr[1] - this.xr[0]) * w;
  };
  Plot.prototype.py = function (y) {
    var h = this.canvas.height - this.m.t - this.m.b;
    return this.m.t + (1 - (y - this.yr[0]) / (this.yr[1] - this.yr[0])) * h;
  };
  Plot.prototype.drawBase = function () {
    var c = this.base.getContext("2d"), o = this.opts, self = this;
    var W = this.base.width, H = this.base.height, m = this.m;
    c.fillStyle = "#fff"; c.fillRect(0, 0, W, H);
    c.font = "11px sans-serif"; c.strokeStyle = "#e3e6eb"; c.fillStyle = "#444"; c.lineWidth = 1;
    niceTicks(this.xr[0], this.xr[1], 8).forEach(function (v) {
      var x = self.px(v); c.beginPath(); c.moveTo(x, m.t); c.lineTo(x, H - m.b); c.stroke();
      c.textAlign = "center"; c.fillText(tickText(v), x, H - m.b + 13);
    });
    niceTicks(this.yr[0], this.yr[1], 5).forEach(function (v) {
      var y = self.py(v); c.beginPath(); c.moveTo(m.l, y); c.lineTo(W - m.r, y); c.stroke();
      c.textAlign = "right"; c.fillText(tickText(v), m.l - 4, y + 4);
    });
    c.strokeStyle = "#888"; c.strokeRect(m.l, m.t, W - m.l - m.r, H - m.t - m.b);
    c.textAlign = "center"; c.fillText(o.xlabel || "", (m.l + W - m.r) / 2, H - 6);
    c.save(); c.translate(12, (m.t + H - m.b) / 2); c.rotate(-Math.PI / 2);
    c.fillText(o.ylabel || "", 0, 0); c.restore();
    c.save(); c.beginPath(); c.rect(m.l, m.t, W - m.l - m.r, H - m.t - m.b); c.clip();
    if (o.zero) {
      c.strokeStyle = "#000"; c.beginPath(); c.moveTo(m.l, this.py(0));
      c.lineTo(W - m.r, this.py(0)); c.stroke();
    }
    (o.hlines || []).forEach(function (h) {
      c.strokeStyle = h.color; c.setLineDash(HLINE_DASH); c.beginPath();
      c.moveTo(m.l, self.py(h.y)); c.lineTo(W - m.r, self.py(h.y)); c.stroke(); c.setLineDash([]);
    });
    (o.vlines || []).forEach(function (v) {
      if (!finite(v.x)) return;
      c.strokeStyle = v.color; c.setLineDash([2, 3]); c.beginPath();
      c.moveTo(self.px(v.x), m.t); c.lineTo(self.px(v.x), H - m.b); c.stroke(); c.setLineDash([]);
    });
    o.lines.forEach(function (L) {
      c.strokeStyle = L.color; c.lineWidth = L.width || 1.3; c.setLineDash(L.dash || []);
      c.beginPath(); var pen = false;
      for (var i = 0; i < L.x.length; i++) {
        if (!finite(L.x[i]) || !finite(L.y[i])) { pen = false; continue; }
        var x = self.px(L.x[i]), y = self.py(L.y[i]);
        if (pen) c.lineTo(x, y); else { c.moveTo(x, y); pen = true; }
      }
      c.stroke(); c.setLineDash([]);
    });
    c.restore();
    var lx = m.l + 6, legend = [];  // legend along the top: each sample drawn as its line is
    c.textAlign = "left";
    o.lines.map(function (L) { return [L, L.dash || [], L.width || 1.3]; })
      .concat((o.hlines || []).map(function (h) { return [h, HLINE_DASH, 1]; }))
      .forEach(function (entry) {
        var L = entry[0];
        if (!L.label) return;
        c.strokeStyle = L.color; c.lineWidth = Math.max(entry[2], 1.5); c.setLineDash(entry[1]);
        c.beginPath(); c.moveTo(lx, 10.5); c.lineTo(lx + 22, 10.5); c.stroke(); c.setLineDash([]);
        legend.push({ label: L.label, x0: lx, x1: lx + 22, y: 10, dash: entry[1] });
        c.fillStyle = "#333"; c.fillText(L.label, lx + 26, 14);
        lx += 34 + c.measureText(L.label).width;
      });
    this.canvas.setAttribute("data-legend", JSON.stringify(legend));
  };
  Plot.prototype.draw = function (T) {
    var c = this.ctx, m = this.m, H = this.canvas.height, self = this;
    c.drawImage(this.base, 0, 0);
    if (!finite(T)) return;
    var x = this.px(T);
    c.strokeStyle = "#111"; c.lineWidth = 1; c.beginPath(); c.moveTo(x, m.t);
    c.lineTo(x, H - m.b); c.stroke();
    var texts = [];
    this.opts.lines.forEach(function (L) {
      var i = indexAt(L.x, T);
      if (i < 0 || !finite(L.y[i])) return;
      c.fillStyle = L.color; c.beginPath();
      c.arc(x, self.py(L.y[i]), 3, 0, 2 * Math.PI); c.fill();
      if (L.label) texts.push(L.label + " " + tickText(Math.round(L.y[i] * 1e3) / 1e3));
    });
    c.font = "11px sans-serif"; c.fillStyle = "#111"; c.textAlign = "right";
    c.fillText("t = " + T.toFixed(2) + " s   " + texts.join("   "),
               this.canvas.width - m.r - 4, H - m.b - 6);
  };

  /* ---- 3-D view: flights over a tilting deck ---- */
  function Scene(canvas, flights, opts) {
    this.canvas = canvas; this.ctx = canvas.getContext("2d");
    this.flights = flights; this.opts = opts;
    this.az = -2.3; this.el = 0.42; this.zoom = 1.0; this.relative = true;
    this.extent(); this.bind();
  }
  Scene.prototype.extent = function () {
    var lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity], rel = this.relative;
    this.flights.forEach(function (f) {
      var F = f.frames;
      for (var i = 0; i < F.t.length; i++) {
        var p = F.pos[i], s = F.ship[i];
        if (!ok3(p) || !ok3(s)) continue;
        [rel ? sub(p, s) : p, rel ? [0, 0, 0] : s].forEach(function (q) {
          for (var k = 0; k < 3; k++) { lo[k] = Math.min(lo[k], q[k]); hi[k] = Math.max(hi[k], q[k]); }
        });
      }
    });
    if (!finite(lo[0])) { lo = [-1, -1, -1]; hi = [1, 1, 1]; }
    this.centre = scale(add(lo, hi), 0.5);
    var span = Math.max(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2], 1.0);
    this.radius = 0.6 * span;
    this.deckHalf = Math.max(3 * this.opts.targetHalf, 0.16 * span);
  };
  Scene.prototype.bind = function () {
    var self = this, drag = null;
    this.canvas.addEventListener("mousedown", function (e) { drag = [e.clientX, e.clientY]; });
    window.addEventListener("mouseup", function () { drag = null; });
    window.addEventListener("mousemove", function (e) {
      if (!drag) return;
      self.az -= (e.clientX - drag[0]) * 0.01;
      self.el = Math.max(-1.4, Math.min(1.5, self.el + (e.clientY - drag[1]) * 0.01));
      drag = [e.clientX, e.clientY]; self.redraw();
    });
    this.canvas.addEventListener("wheel", function (e) {
      e.preventDefault();
      self.zoom = Math.max(0.2, Math.min(20, self.zoom * Math.exp(-e.deltaY * 0.001)));
      self.redraw();
    }, { passive: false });
  };
  Scene.prototype.setRelative = function (rel) { this.relative = rel; this.extent(); this.redraw(); };
  Scene.prototype.redraw = function () { if (this.lastT !== undefined) this.draw(this.lastT); };
  /* NED point to canvas pixels, or null behind the eye: the eye orbits the centre in ENU */
  Scene.prototype.projector = function (offset) {
    var W = this.canvas.width, H = this.canvas.height, fov = 0.7;
    var dist = this.radius / Math.sin(fov / 2) / this.zoom;
    var dir = [Math.cos(this.el) * Math.cos(this.az), Math.cos(this.el) * Math.sin(this.az),
               Math.sin(this.el)];
    var c = this.centre, cE = [c[1], c[0], -c[2]];
    var eye = add(cE, scale(dir, dist)), f = scale(dir, -1);
    var r = unit(cross(f, [0, 0, 1])), u = cross(r, f), F = H / 2 / Math.tan(fov / 2);
    return function (p) {
      var q = sub(p, offset), e = sub([q[1], q[0], -q[2]], eye);
      var z = dot(e, f);
      if (!(z > 1e-3)) return null;
      return [W / 2 + F * dot(e, r) / z, H / 2 - F * dot(e, u) / z];
    };
  };
  function polyline(c, P, pts, close) {
    var pen = false;
    c.beginPath();
    for (var i = 0; i < pts.length; i++) {
      var s = pts[i] ? P(pts[i]) : null;
      if (!s) { pen = false; continue; }
      if (pen) c.lineTo(s[0], s[1]); else { c.moveTo(s[0], s[1]); pen = true; }
    }
    if (close) c.closePath();
  }
  /* camera rays in inertial axes: gimbal = the virtual camera, axes parallel to NED */
  function cameraRays(cam, Rb) {
    var f = cam.focal_mm, rays = [];
    if (cam.shape === "rectangle") {
      var a = cam.half_widths_mm[0] / f, b = cam.half_widths_mm[1] / f;
      rays = [[a, b, 1], [-a, b, 1], [-a, -b, 1], [a, -b, 1]];
    } else {
      var rho = cam.radius_mm / f;
      for (var k = 0; k < 24; k++) {
        var th = 2 * Math.PI * k / 24; rays.push([rho * Math.cos(th), rho * Math.sin(th), 1]);
      }
    }
    var Rc = [[1, 0, 0], [0, 1, 0], [0, 0, 1]];
    if (cam.model === "strapdown") {
      var ti = cam.tilt_deg * Math.PI / 180, ct = Math.cos(ti), st = Math.sin(ti);
      Rc = matmul(Rb, [[ct, 0, st], [0, 1, 0], [-st, 0, ct]]);
    }
    return rays.map(function (v) { return unit(mul(Rc, v)); });
  }
  Scene.prototype.draw = function (T) {
    this.lastT = T;
    var c = this.ctx, W = this.canvas.width, H = this.canvas.height, self = this;
    c.fillStyle = "#fbfcfe"; c.fillRect(0, 0, W, H);
    var lead = this.flights[0].frames, i0 = Math.max(0, indexAt(lead.t, T));
    var ship = lead.ship[i0], Rs = eulerToR(lead.euler[i0]);
    var offset = this.relative ? ship : [0, 0, 0];
    var P = this.projector(offset), L = this.deckHalf, s = this.opts.targetHalf;
    /* a level grid through the deck centre */
    c.strokeStyle = "#e4e7ec"; c.lineWidth = 1;
    var G = Math.ceil(this.radius * 1.6), step = niceTicks(0, G, 6)[1] || 1;
    var gc = this.relative ? ship : [Math.round(this.centre[0] / step) * step,
                                     Math.round(this.centre[1] / step) * step, ship[2]];
    for (var g = -G; g <= G + 1e-9; g += step) {
      polyline(c, P, [add(gc, [g, -G, 0]), add(gc, [g, G, 0])]); c.stroke();
      polyline(c, P, [add(gc, [-G, g, 0]), add(gc, [G, g, 0])]); c.stroke();
    }
    var scales = this.drawScales(P, gc, G, step, ship);
    /* the deck, its bow line and the target square */
    function deck(x, y) { return add(ship, mul(Rs, [x, y, 0])); }
    polyline(c, P, [deck(L, L), deck(-L, L), deck(-L, -L), deck(L, -L)], true);
    c.fillStyle = "rgba(120,130,150,0.35)"; c.fill(); c.strokeStyle = "#5a6478"; c.stroke();
    polyline(c, P, [deck(0, 0), deck(1.4 * L, 0)]); c.strokeStyle = "#5a6478"; c.stroke();
    var corners = [[s, s], [-s, s], [-s, -s], [s, -s]].map(function (q) { return deck(q[0], q[1]); });
    polyline(c, P, corners, true); c.strokeStyle = "#222"; c.stroke();
    corners.forEach(function (q, k) {
      var p = P(q); if (!p) return;
      c.fillStyle = POINT_COLORS[k]; c.beginPath(); c.arc(p[0], p[1], 3.5, 0, 2 * Math.PI); c.fill();
    });
    var axisLen = Math.max(0.25, 0.12 * this.radius), fov = [];
    this.flights.forEach(function (fl, n) {
      var F = fl.frames, i = indexAt(F.t, T); if (i < 0) return;
      var color = fl.color || "#333";
      function at(k) {
        var p = F.pos[k];
        if (!ok3(p)) return null;
        return self.relative ? add(sub(p, F.ship[k]), ship) : p;
      }
      var past = [], future = [];
      for (var k = 0; k < F.t.length; k++) (k <= i ? past : future).push(at(k));
      if (past.length) future.unshift(past[past.length - 1]);
      c.lineWidth = 1; c.strokeStyle = "rgba(90,90,90,0.25)"; c.setLineDash([4, 4]);
      polyline(c, P, future); c.stroke(); c.setLineDash([]);
      c.lineWidth = 2; c.strokeStyle = color; polyline(c, P, past); c.stroke();
      var p = at(i), q = F.quat[i];
      if (!p || !q || !finite(q[0])) return;
      var Rb = quatToR(q), cam = self.opts.camera;
      var apex = add(p, mul(Rb, cam.mount_m)), nrm = mul(Rs, [0, 0, 1]);
      var cut = false, foot = cameraRays(cam, Rb).map(function (d) {
        var den = dot(nrm, d), t = den > 1e-6 ? dot(nrm, sub(ship, apex)) / den : -1;
        if (!(t > 0) || t > 4 * self.radius) t = 0.6 * self.radius;
        var kept = self.inside(P, apex, d, t);  // a ray ends where it leaves the canvas
        if (kept < t) cut = true;
        return add(apex, scale(d, kept));
      });
      c.lineWidth = 1;
      polyline(c, P, foot, true); c.fillStyle = "rgba(255,200,40,0.10)"; c.fill();
      c.strokeStyle = "rgba(200,140,0,0.9)"; c.setLineDash(cut ? [3, 3] : []); c.stroke();
      c.setLineDash([]);
      var every = Math.max(1, Math.floor(foot.length / 6));
      for (var k2 = 0; k2 < foot.length; k2 += every) {
        polyline(c, P, [apex, foot[k2]]); c.strokeStyle = "rgba(200,140,0,0.55)"; c.stroke();
      }
      if (n === 0) fov = [P(apex)].concat(foot.map(P));
      var disc = [];  // rotor disc in the body x-y plane
      for (var a = 0; a <= 24; a++) {
        var th = 2 * Math.PI * a / 24;
        disc.push(add(p, mul(Rb, [0.8 * axisLen * Math.cos(th), 0.8 * axisLen * Math.sin(th), 0])));
      }
      polyline(c, P, disc); c.strokeStyle = color; c.lineWidth = 1.2; c.stroke();
      for (var ax = 0; ax < 3; ax++) {
        var e = [0, 0, 0]; e[ax] = axisLen;
        polyline(c, P, [p, add(p, mul(Rb, e))]);
        c.strokeStyle = AXIS_COLORS[ax]; c.lineWidth = 2.5; c.stroke();
      }
      if (self.flights.length > 1) {
        var sp = P(p); if (sp) { c.fillStyle = color; c.font = "12px sans-serif";
          c.fillText(fl.name, sp[0] + 8, sp[1] - 8); }
      }
      if (n === 0) self.height = -sub(p, ship)[2];
    });
    c.lineWidth = 1; c.fillStyle = "#333"; c.font = "12px sans-serif"; c.textAlign = "left";
    c.fillText("t = " + T.toFixed(2) + " s" + (finite(this.height) ? ", " +
               this.height.toFixed(2) + " m above the deck centre" : ""), 10, 18);
    c.fillText(this.relative ? "deck-relative (translation)" : "inertial", 10, H - 10);
    /* what the page's tests read: the first flight's field-of-view lines (apex, then the
       ends of its rays) and the scale labels, in canvas pixels */
    this.canvas.setAttribute("data-fov", JSON.stringify(fov));
    this.canvas.setAttribute("data-scales", JSON.stringify(scales));
  };
  /* the largest t <= tMax at which apex + t d still projects inside the canvas (inset by
     a few pixels), by bisection; tMax when the whole ray is inside */
  Scene.prototype.inside = function (P, apex, d, tMax) {
    var W = this.canvas.width, H = this.canvas.height, pad = 6;
    function ok(t) {
      var s = P(add(apex, scale(d, t)));
      return s && s[0] >= pad && s[0] <= W - pad && s[1] >= pad && s[1] <= H - pad;
    }
    if (ok(tMax)) return tMax;
    if (!ok(0)) return 0;
    var lo = 0, hi = tMax;
    for (var k = 0; k < 30; k++) { var mid = 0.5 * (lo + hi); if (ok(mid)) lo = mid; else hi = mid; }
    return lo;
  };
  /* axis scales: metres along the level grid's x and y lines and a vertical ruler at the
     deck centre; a label is drawn only where it falls inside the canvas */
  Scene.prototype.drawScales = function (P, gc, G, step, ship) {
    var c = this.ctx, W = this.canvas.width, H = this.canvas.height, rel = this.relative;
    var out = [];
    c.save(); c.font = "10px sans-serif"; c.fillStyle = "#6b7280"; c.textAlign = "center";
    function put(p3, text, dry) {
      var s = P(p3);
      if (!s || s[0] < 12 || s[0] > W - 12 || s[1] < 24 || s[1] > H - 22) return false;
      if (!dry) { c.fillText(text, s[0], s[1] + 4); out.push([text, s[0], s[1]]); }
      return true;
    }
    function along(axis, edge, dry) {  // tick labels of one horizontal axis, on the line at edge
      var shown = 0;
      for (var g = -G; g <= G + 1e-9; g += step) {
        var p = axis === 0 ? [g, edge, 0] : [edge, g, 0];
        var value = g + (rel ? 0 : gc[axis]);
        if (put(add(gc, p), tickText(Math.round(value * 1e6) / 1e6), dry)) shown++;
      }
      return shown;
    }
    var names = ["x (m)", "y (m)"];
    for (var axis = 0; axis < 2; axis++) {  // on the grid's edge, else on its centre line
      var edge = along(axis, -G, true) >= 2 ? -G : 0;
      along(axis, edge, false);
      var end = axis === 0 ? [G + 0.6 * step, edge, 0] : [edge, G + 0.6 * step, 0];
      put(add(gc, end), names[axis]);
    }
    var top = 0;  // the ruler: from the deck up to the highest point of the flights
    this.flights.forEach(function (f) {
      f.frames.pos.forEach(function (p, i) {
        var s = f.frames.ship[i];
        if (ok3(p) && ok3(s)) top = Math.max(top, s[2] - p[2]);
      });
    });
    var tick = niceTicks(0, Math.max(top, 1), 4), base = add(ship, [0, 0, 0]);
    c.strokeStyle = "#9aa3b2"; c.lineWidth = 1;
    polyline(c, P, [base, add(base, [0, 0, -tick[tick.length - 1]])]); c.stroke();
    tick.forEach(function (h) { if (h > 0) put(add(base, [0, 0, -h]), tickText(h) + " m"); });
    c.restore();
    return out;
  };

  /* ---- image plane: field of view and the four points ---- */
  function ImagePlane(canvas, flights, cam) {
    this.canvas = canvas; this.ctx = canvas.getContext("2d"); this.flights = flights; this.cam = cam;
    var fov = cam.shape === "rectangle" ? Math.max(cam.half_widths_mm[0], cam.half_widths_mm[1])
                                         : cam.radius_mm;
    var reach = fov;
    flights.forEach(function (f) {
      f.frames.u.forEach(function (row, i) {
        for (var k = 0; k < 4; k++) {
          var u = row[k], n = f.frames.n[i][k];
          if (finite(u) && finite(n)) reach = Math.max(reach, Math.abs(u), Math.abs(n));
        }
      });
    });
    this.half = Math.min(1.15 * reach, 3 * fov);
  }
  ImagePlane.prototype.draw = function (T) {
    var c = this.ctx, W = this.canvas.width, H = this.canvas.height, half = this.half, cam = this.cam;
    var m = 34, S = (Math.min(W, H) - 2 * m) / (2 * half), cx = W / 2, cy = H / 2 + 6;
    function X(u) { return cx + u * S; } function Y(n) { return cy - n * S; }
    c.fillStyle = "#fff"; c.fillRect(0, 0, W, H);
    c.font = "11px sans-serif"; c.strokeStyle = "#eceef2"; c.fillStyle = "#555"; c.lineWidth = 1;
    niceTicks(-half, half, 6).forEach(function (v) {
      c.beginPath(); c.moveTo(X(v), Y(-half)); c.lineTo(X(v), Y(half)); c.stroke();
      c.beginPath(); c.moveTo(X(-half), Y(v)); c.lineTo(X(half), Y(v)); c.stroke();
      c.textAlign = "center"; c.fillText(tickText(v), X(v), Y(-half) + 13);
      c.textAlign = "right"; c.fillText(tickText(v), X(-half) - 3, Y(v) + 4);
    });
    c.strokeStyle = "#999"; c.strokeRect(X(-half), Y(half), 2 * half * S, 2 * half * S);
    c.textAlign = "center"; c.fillText("u (mm)", cx, H - 4);
    c.save(); c.translate(10, cy); c.rotate(-Math.PI / 2); c.fillText("n (mm)", 0, 0); c.restore();
    c.strokeStyle = "#2a9d3a"; c.lineWidth = 2; c.beginPath();
    if (cam.shape === "rectangle") {
      var a = cam.half_widths_mm[0], b = cam.half_widths_mm[1];
      c.rect(X(-a), Y(b), 2 * a * S, 2 * b * S);
    } else { c.arc(cx, cy, cam.radius_mm * S, 0, 2 * Math.PI); }
    c.stroke();
    c.save(); c.beginPath(); c.rect(X(-half), Y(half), 2 * half * S, 2 * half * S); c.clip();
    var multi = this.flights.length > 1, texts = [];
    this.flights.forEach(function (fl) {
      var F = fl.frames, i = indexAt(F.t, T); if (i < 0) return;
      for (var k = 0; k < 4; k++) {
        var color = multi ? fl.color : POINT_COLORS[k];
        c.strokeStyle = color; c.globalAlpha = 0.45; c.lineWidth = 1; c.beginPath();
        var pen = false;
        for (var j = 0; j <= i; j++) {
          var u = F.u[j][k], n = F.n[j][k];
          if (!finite(u) || !finite(n)) { pen = false; continue; }
          if (pen) c.lineTo(X(u), Y(n)); else { c.moveTo(X(u), Y(n)); pen = true; }
        }
        c.stroke(); c.globalAlpha = 1;
      }
      var now = [0, 1, 2, 3].map(function (k) { return [F.u[i][k], F.n[i][k]]; });
      c.strokeStyle = multi ? fl.color : "#333"; c.lineWidth = 1; c.beginPath();
      now.forEach(function (q, k) { if (k) c.lineTo(X(q[0]), Y(q[1])); else c.moveTo(X(q[0]), Y(q[1])); });
      c.closePath(); c.stroke();
      now.forEach(function (q, k) {
        if (!finite(q[0]) || !finite(q[1])) return;
        c.fillStyle = multi ? fl.color : POINT_COLORS[k]; c.beginPath();
        c.arc(X(q[0]), Y(q[1]), 4.5, 0, 2 * Math.PI); c.fill();
      });
      var r = 0;
      now.forEach(function (q) { if (finite(q[0]) && finite(q[1])) r = Math.max(r, Math.hypot(q[0], q[1])); });
      texts.push((multi ? fl.name + ": " : "") + "largest radius " + r.toFixed(2) + " mm");
    });
    c.restore();
    c.fillStyle = "#333"; c.font = "12px sans-serif"; c.textAlign = "left";
    c.fillText("t = " + T.toFixed(2) + " s   " + texts.join("; "), 8, 14);
  };

  /* ---- the player: slider, play/pause, speed ---- */
  function Player(times, views) {
    var slider = $("slider"), play = $("play"), clock = $("clock"), speed = $("speed");
    var playing = false, last = null, T = times[0];
    slider.max = String(times.length - 1); slider.value = "0";
    function show(i) {
      T = times[i]; clock.textContent = "t = " + T.toFixed(2) + " s of " + times[times.length - 1].toFixed(2) + " s";
      views.forEach(function (v) { v.draw(T); });
    }
    function tick(now) {
      if (!playing) return;
      if (last !== null) T += (now - last) / 1000 * parseFloat(speed.value);
      last = now;
      var i = indexAt(times, T);
      if (i >= times.length - 1) { i = times.length - 1; playing = false; play.textContent = "Play"; }
      slider.value = String(i); show(i); if (playing) requestAnimationFrame(tick);
    }
    slider.addEventListener("input", function () { show(parseInt(slider.value, 10)); });
    play.addEventListener("click", function () {
      playing = !playing; play.textContent = playing ? "Pause" : "Play"; last = null;
      if (playing) {
        if (parseInt(slider.value, 10) >= times.length - 1) { slider.value = "0"; T = times[0]; }
        requestAnimationFrame(tick);
      }
    });
    show(0);
  }

  function curvePlots(flights, thrustMax) {
    var multi = flights.length > 1, views = [];
    function lines(key, f) {
      return flights.map(function (fl, k) {
        return { x: fl.curves.t, y: fl.curves[key].map(f || function (v) { return v; }),
                 color: multi ? fl.color : RUN_COLORS[1], label: multi ? fl.name : key };
      });
    }
    var contact = flights.map(function (fl) { return { x: fl.contact_t, color: fl.color || "#555" }; });
    if ($("plot-h")) views.push(new Plot($("plot-h"), { lines: lines("h"), zero: true, vlines: contact,
      xlabel: "landing-phase time (s)", ylabel: "h (mm\u00b2)" }));
    if ($("plot-thrust")) {
      var L = lines("thrust");
      if (!multi) { L[0].label = "applied"; L.push({ x: flights[0].curves.t,
        y: flights[0].curves.thrust_demand, color: "#ff7f0e", label: "demanded", dash: [5, 3], width: 1 }); }
      views.push(new Plot($("plot-thrust"), { lines: L, vlines: contact,
        hlines: [{ y: thrustMax, color: "#555", label: "limit" }],
        xlabel: "landing-phase time (s)", ylabel: "thrust (N)" }));
    }
    if ($("plot-error")) views.push(new Plot($("plot-error"), { lines: flights.map(function (fl) {
      var F = fl.frames, y = F.pos.map(function (p, i) {
        var s = F.ship[i]; return ok3(p) && ok3(s) ? Math.sqrt(dot(sub(p, s), sub(p, s))) : null; });
      return { x: F.t, y: y, color: fl.color, label: fl.name };
    }), zero: true, vlines: contact, xlabel: "landing-phase time (s)", ylabel: "distance to deck centre (m)" }));
    if ($("plot-gear")) views.push(new Plot($("plot-gear"), { lines: lines("gear"), zero: true,
      vlines: contact, xlabel: "landing-phase time (s)", ylabel: "gear above deck (m)" }));
    return views;
  }

  function startReplay(flights, cam, targetHalf, thrustMax) {
    var scene = new Scene($("view3d"), flights, { camera: cam, targetHalf: targetHalf });
    var image = new ImagePlane($("image"), flights, cam);
    var longest = flights.reduce(function (a, b) {
      return b.frames.t[b.frames.t.length - 1] > a.frames.t[a.frames.t.length - 1] ? b : a; });
    var follow = $("follow");
    if (follow) follow.addEventListener("change", function () { scene.setRelative(follow.checked); });
    Player(longest.frames.t, [scene, image].concat(curvePlots(flights, thrustMax)));
  }

  /* ---- campaign: landing points, histograms, sortable table ---- */
  function landingPoints(canvas, pts, half) {
    var c = canvas.getContext("2d"), W = canvas.width, H = canvas.height, m = 40;
    var reach = 1.5 * half;
    pts.x.forEach(function (x, i) { var y = pts.y[i];
      if (finite(x) && finite(y)) reach = Math.max(reach, 1.1 * Math.abs(x), 1.1 * Math.abs(y)); });
    var S = (Math.min(W, H) - 2 * m) / (2 * reach), cx = W / 2, cy = H / 2;
    function X(x) { return cx + x * S; } function Y(y) { return cy - y * S; }
    c.fillStyle = "#fff"; c.fillRect(0, 0, W, H); c.font = "11px sans-serif";
    c.strokeStyle = "#eceef2"; c.fillStyle = "#555";
    niceTicks(-reach, reach, 6).forEach(function (v) {
      c.beginPath(); c.moveTo(X(v), Y(-reach)); c.lineTo(X(v), Y(reach)); c.stroke();
      c.beginPath(); c.moveTo(X(-reach), Y(v)); c.lineTo(X(reach), Y(v)); c.stroke();
      c.textAlign = "center"; c.fillText(tickText(v), X(v), Y(-reach) + 13);
      c.textAlign = "right"; c.fillText(tickText(v), X(-reach) - 3, Y(v) + 4);
    });
    c.textAlign = "center"; c.fillText("x (m)", cx, H - 6);
    c.save(); c.translate(10, cy); c.rotate(-Math.PI / 2); c.fillText("y (m)", 0, 0); c.restore();
    c.fillStyle = "rgba(120,130,150,0.25)"; c.fillRect(X(-half), Y(half), 2 * half * S, 2 * half * S);
    c.strokeStyle = "#222"; c.lineWidth = 1.5; c.strokeRect(X(-half), Y(half), 2 * half * S, 2 * half * S);
    var inside = 0, shown = 0;
    pts.x.forEach(function (x, i) {
      var y = pts.y[i]; if (!finite(x) || !finite(y)) return;
      shown++;  // inside the square as summary.json counts it, not from the rounded x, y
      var inn = pts.inside ? pts.inside[i] === true : Math.abs(x) <= half && Math.abs(y) <= half;
      if (inn) inside++;
      c.fillStyle = inn ? "#1f77b4" : "#d62728"; c.beginPath();
      c.arc(X(x), Y(y), 3, 0, 2 * Math.PI); c.fill();
    });
    c.fillStyle = "#333"; c.textAlign = "left"; c.font = "12px sans-serif";
    var caption = shown + " runs, " + inside + " inside the " + (2 * half).toFixed(2) + " m square";
    c.fillText(caption, 8, 16); canvas.setAttribute("data-caption", caption);
  }
  function histogram(canvas, h) {
    var c = canvas.getContext("2d"), W = canvas.width, Hh = canvas.height;
    if (!h.counts.length) {
      c.fillStyle = "#fff"; c.fillRect(0, 0, W, Hh); c.fillStyle = "#555"; c.font = "12px sans-serif";
      c.fillText(h.title + ": no run has this value", 10, 20); return;
    }
    var x = [], y = [];
    h.counts.forEach(function (n, i) { x.push(h.edges[i], h.edges[i], h.edges[i + 1], h.edges[i + 1]);
                                       y.push(0, n, n, 0); });
    var p = new Plot(canvas, { lines: [{ x: x, y: y, color: "#1f77b4", label: h.title + " (" + h.n + " runs)" }],
      xrange: finite(h.marker) ? [Math.min(h.edges[0], h.marker), Math.max(h.edges[h.edges.length - 1], h.marker)] : null,
      vlines: finite(h.marker) ? [{ x: h.marker, color: "#000" }] : [], zero: true,
      xlabel: h.xlabel, ylabel: "runs" });
    var c2 = p.base.getContext("2d");
    c2.save(); c2.fillStyle = "rgba(31,119,180,0.35)";
    h.counts.forEach(function (n, i) {
      var x0 = p.px(h.edges[i]), x1 = p.px(h.edges[i + 1]), y0 = p.py(0), y1 = p.py(n);
      c2.fillRect(x0, y1, x1 - x0, y0 - y1);
    });
    c2.restore(); p.draw(NaN);
  }
  function sortable(tableEl) {
    var heads = tableEl.querySelectorAll("th");
    heads.forEach(function (th, col) {
      th.addEventListener("click", function () {
        var asc = !th.classList.contains("asc");
        heads.forEach(function (h) { h.classList.remove("asc", "desc"); });
        th.classList.add(asc ? "asc" : "desc");
        var body = tableEl.tBodies[0], rows = Array.prototype.slice.call(body.rows);
        function key(r) {
          var v = r.cells[col].getAttribute("data-v");
          if (v === null || v === "") return [2, 0];
          var n = Number(v); return isNaN(n) ? [1, v] : [0, n];
        }
        rows.sort(function (a, b) {
          var ka = key(a), kb = key(b);
          if (ka[0] !== kb[0]) return ka[0] - kb[0];  // numbers, then text, blanks last
          var d = ka[1] < kb[1] ? -1 : ka[1] > kb[1] ? 1 : 0;
          return asc ? d : -d;
        });
        rows.forEach(function (r) { body.appendChild(r); });
      });
    });
  }

  function start() {
    document.querySelectorAll("table.sortable").forEach(sortable);
    if (D.kind === "run" && D.frames) {
      startReplay([{ name: "run", color: "#222", frames: D.frames, curves: D.curves,
                     contact_t: D.contact_t }], D.camera, D.target_half_side_m, D.thrust_max_n);
    } else if (D.kind === "comparison" && D.profiles && D.profiles.length) {
      var flights = D.profiles.map(function (p, k) {
        return { name: p.name, color: RUN_COLORS[k % RUN_COLORS.length], frames: p.frames,
                 curves: p.curves, contact_t: p.contact_t };
      });
      startReplay(flights, D.camera, D.target_half_side_m, D.thrust_max_n);
    } else if (D.kind === "campaign") {
      if ($("landing-points")) landingPoints($("landing-points"), D.points, D.target_half_side_m);
      (D.histograms || []).forEach(function (h, k) {
        var el = $("hist-" + k); if (el) histogram(el, h);
      });
    }
    document.body.setAttribute("data-ready", "1");
  }
  start();
})();
