// mudra serve: what the three pages share. Plain JavaScript, no libraries.
"use strict";

const Mudra = {};

// The landmark order the server sends (robot::LANDMARKS).
Mudra.L = { head: 0, neck: 1, lsh: 2, rsh: 3, lel: 4, rel: 5, lha: 6, rha: 7,
            lhip: 8, rhip: 9, lkn: 10, rkn: 11, lan: 12, ran: 13, lso: 14, rso: 15 };

Mudra.el = (tag, attrs, ...children) => {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs || {})) {
    if (k === "class") e.className = v; else if (k === "text") e.textContent = v; else e.setAttribute(k, v);
  }
  for (const c of children) e.append(c);
  return e;
};

Mudra.fmt = (v) => (v === null || v === undefined ? "-" : Math.abs(v) >= 100 ? v.toFixed(1) : v.toPrecision(4));

// The WebSocket to the server's engine for this tab.
Mudra.connect = function (model, onMessage, onState) {
  const url = (location.protocol === "https:" ? "wss://" : "ws://") + location.host + "/ws" +
    (model ? "?model=" + encodeURIComponent(model) : "");
  const ws = new WebSocket(url);
  ws.binaryType = "arraybuffer";
  ws.onopen = () => onState("connected");
  ws.onclose = (e) => onState("closed" + (e.reason ? ": " + e.reason : ""));
  ws.onerror = () => onState("connection error");
  ws.onmessage = (m) => {
    if (typeof m.data !== "string") return;
    let msg;
    try { msg = JSON.parse(m.data); } catch (_) { return; }
    onMessage(msg);
  };
  return ws;
};

// The camera, scaled into a canvas of the working size, sent as JPEG at up to `fps` frames a
// second; a frame is skipped while the previous one is still being encoded or the socket has
// more than a few frames unsent.
Mudra.Camera = class {
  constructor(video, canvas, width, height) {
    this.video = video; this.canvas = canvas;
    canvas.width = width; canvas.height = height;
    this.ctx = canvas.getContext("2d");
    this.encoding = false; this.sent = 0; this.skipped = 0; this.sentAt = new Map();
    this.overlay = null;
  }
  async start() {
    const stream = await navigator.mediaDevices.getUserMedia({ video: { width: 640, height: 480 }, audio: false });
    this.video.srcObject = stream;
    await this.video.play();
  }
  draw() {
    const c = this.canvas;
    if (this.video.readyState >= 2) this.ctx.drawImage(this.video, 0, 0, c.width, c.height);
  }
  send(ws, fps) {
    const tick = () => {
      this.draw();
      if (ws.readyState === WebSocket.OPEN && !this.encoding && ws.bufferedAmount < 200000 && this.video.readyState >= 2) {
        this.encoding = true;
        this.canvas.toBlob((blob) => {
          this.encoding = false;
          if (!blob || ws.readyState !== WebSocket.OPEN) return;
          this.sentAt.set(this.sent, performance.now());
          if (this.sentAt.size > 300) this.sentAt.delete(this.sent - 300);
          this.sent += 1;
          ws.send(blob);
        }, "image/jpeg", 0.8);
      } else {
        this.skipped += 1;
      }
      if (this.overlay) this.overlay(this.ctx);
    };
    this.timer = setInterval(tick, 1000 / fps);
  }
  stop() { clearInterval(this.timer); }
};

// Every class's score as bars, best first; the best class green.
// What the engine saw, drawn on the camera picture: the last frame's moving region (a box) and
// its topmost point (the fingertip, for tracked models; blue where it is the fingertip of the
// hand landmarks the model's tracker follows), the fingertip's recent trail, and for a few
// seconds the path the tracker followed over the last gesture; for a sign model, the body and
// both hands the holistic tracker saw over the last sign, replayed at its pace.
Mudra.HAND_BONES = [[0, 1, 2, 3, 4], [0, 5, 6, 7, 8], [5, 9, 10, 11, 12], [9, 13, 14, 15, 16], [13, 17, 18, 19, 20], [0, 17]];
Mudra.Sight = class {
  constructor() { this.region = null; this.tip = null; this.followed = false; this.trail = []; this.path = null; this.body = null; this.bodyDrawn = 0; }
  // A frame message; counts what was seen in `state` (for the browser tests).
  frame(frame, state) {
    this.region = frame.region || null; this.tip = frame.tip || null; this.followed = !!frame.tip_followed;
    if (this.followed) state.followedTips = (state.followedTips || 0) + 1;
    if (this.tip) { this.trail.push(this.tip); if (this.trail.length > 20) this.trail.shift(); }
    else if (frame.phase === "idle") this.trail = [];
    state.seen = { region: this.region, tip: this.tip };
    if (this.region) state.regions = (state.regions || 0) + 1;
    if (this.tip) state.tips = (state.tips || 0) + 1;
  }
  // An event message: its fingertip path, drawn for a few seconds.
  event(event) {
    if (event.path && event.path.length > 1) this.path = { points: event.path, at: performance.now() };
    if (event.body && event.body.frames.length) this.body = { ...event.body, at: performance.now() };
  }
  // The sign's body frames replayed (then its last frame held for a second): the shoulders and
  // arms white, the signer's left hand orange, the right hand blue.
  drawBody(g, W, H) {
    const b = this.body, n = b.frames.length;
    const k = Math.floor((performance.now() - b.at) / 1000 * b.fps);
    if (k >= n + b.fps) { this.body = null; return; }
    const f = b.frames[Math.min(k, n - 1)];
    const line = (pts, idx) => { g.beginPath(); idx.forEach((i, j) => (j ? g.lineTo : g.moveTo).call(g, pts[i][0] * W, pts[i][1] * H)); g.stroke(); };
    if (f.upper.length === 7) {
      g.strokeStyle = "#ffffff"; g.lineWidth = 3;
      line(f.upper, [5, 3, 1, 2, 4, 6]);
      g.fillStyle = "#ffffff"; g.beginPath(); g.arc(f.upper[0][0] * W, f.upper[0][1] * H, 4, 0, 2 * Math.PI); g.fill();
    }
    for (const [hand, colour] of [[f.left, "#f08c00"], [f.right, "#1c7ed6"]]) {
      if (!hand || hand.length !== 21) continue;
      g.strokeStyle = colour; g.lineWidth = 2;
      for (const bone of Mudra.HAND_BONES) line(hand, bone);
    }
    this.bodyDrawn += 1;
  }
  draw(g, W, H) {
    if (this.body) this.drawBody(g, W, H);
    if (this.path && performance.now() - this.path.at < 4000) {
      g.strokeStyle = "#3474d6"; g.lineWidth = 3; g.beginPath();
      this.path.points.forEach(([x, y], i) => (i ? g.lineTo : g.moveTo).call(g, x * W, y * H));
      g.stroke();
    }
    if (this.region) {
      const [x0, y0, x1, y1] = this.region;
      g.strokeStyle = "#2f9e44"; g.lineWidth = 2;
      g.strokeRect(x0 * W, y0 * H, (x1 - x0) * W, (y1 - y0) * H);
    }
    this.trail.forEach(([x, y], i) => {
      g.fillStyle = `rgba(214, 51, 108, ${(0.2 + 0.6 * i / this.trail.length).toFixed(2)})`;
      g.beginPath(); g.arc(x * W, y * H, 2.5, 0, 2 * Math.PI); g.fill();
    });
    if (this.tip) {
      g.fillStyle = this.followed ? "#1c7ed6" : "#d6336c";
      g.beginPath(); g.arc(this.tip[0] * W, this.tip[1] * H, 5, 0, 2 * Math.PI); g.fill();
    }
  }
};

Mudra.drawBars = function (div, scores, lowerIsBetter) {
  div.replaceChildren();
  const vals = scores.map((s) => s[1]).filter((v) => v !== null && isFinite(v));
  if (!vals.length) { div.append(Mudra.el("span", { class: "note", text: "no scores" })); return; }
  const lo = Math.min(...vals), hi = Math.max(...vals), span = hi - lo || 1;
  scores.forEach(([name, v], i) => {
    const good = v === null ? 0 : lowerIsBetter ? (hi - v) / span : (v - lo) / span;
    const bar = Mudra.el("div", { class: "bar" + (i === 0 ? " best" : "") });
    bar.style.width = (8 + 92 * good).toFixed(1) + "%";
    div.append(Mudra.el("span", { text: name }), Mudra.el("div", {}, bar), Mudra.el("span", { class: "value", text: Mudra.fmt(v) }));
  });
  div.append(Mudra.el("span", { class: "note", text: lowerIsBetter ? "distance: shorter bar, farther" : "log-likelihood" }));
};

// The HOAP-2 drawn front and side, as the GIF playback draws it: the same colours, the same
// projections (front: the robot's left on screen right; side: forward on screen right), the
// lower sole on the floor, farther parts first.
Mudra.Robot = class {
  constructor(canvas, rest) {
    this.canvas = canvas; this.ctx = canvas.getContext("2d");
    this.rest = rest; this.motion = null; this.t0 = 0; this.title = "HOAP-2";
    this.frame = 0; this.playing = false;
    // For the browser tests: motions played, frames of them drawn, copied poses drawn.
    this.plays = 0; this.drawn = 0; this.copied = 0;
    this.draw(rest, this.title, 0);
  }
  // A pose copied from the person, drawn unless a motion is playing (a recognised sign's
  // motion plays to its end first).
  pose(points, time) {
    if (this.playing) return false;
    this.copied += 1;
    this.draw(points, "copying you", time);
    return true;
  }
  play(motion) {
    this.motion = motion; this.t0 = performance.now(); this.title = motion.gesture; this.playing = true;
    this.plays += 1;
    const step = () => {
      const k = Math.floor((performance.now() - this.t0) / 1000 / motion.dt);
      if (this.motion !== motion) return;
      const i = Math.min(k, motion.frames.length - 1);
      this.frame = i;
      this.draw(motion.frames[i], motion.gesture, i * motion.dt);
      this.drawn += 1;
      if (k < motion.frames.length - 1) requestAnimationFrame(step); else this.playing = false;
    };
    requestAnimationFrame(step);
  }
  draw(p, title, time) {
    const c = this.canvas, g = this.ctx, w = c.width, h = c.height, L = Mudra.L;
    g.fillStyle = "rgb(236,240,244)"; g.fillRect(0, 0, w, h);
    const floorY = h - 22;
    g.fillStyle = "rgb(196,202,210)"; g.fillRect(0, floorY, w, h - floorY); g.fillRect(w / 2 - 0.5, 26, 1, floorY - 30);
    g.fillStyle = "rgb(150,158,170)"; g.fillRect(0, floorY - 1, w, 2);
    const scale = Math.min(w / 2 / 0.66, (h - 48) / 0.64);
    const LEFT = [52, 116, 214], RIGHT = [228, 118, 40], TORSO = [222, 226, 232], TRIM = [70, 78, 92];
    const shade = (c, f) => "rgb(" + c.map((v) => Math.min(255, Math.round(v * f))).join(",") + ")";
    for (const [panel, view] of [[0, "front"], [1, "side"]]) {
      const cx = w * (0.25 + 0.5 * panel), centre = view === "front" ? 0 : -0.02;
      const hor = (q) => (view === "front" ? q[1] : q[0]);
      const depth = (q) => (view === "front" ? -q[0] : q[1]);
      const proj = (q) => [cx + scale * (hor(q) - centre), floorY - scale * q[2]];
      const mid = (a, b) => a.map((v, i) => (v + b[i]) / 2);
      const shapes = [];
      const bar = (a, b, width, col) => shapes.push({ d: (depth(a) + depth(b)) / 2, f: () => {
        const [x1, y1] = proj(a), [x2, y2] = proj(b);
        g.lineCap = "round";
        g.strokeStyle = shade(col, 0.55); g.lineWidth = scale * width + 2; g.beginPath(); g.moveTo(x1, y1); g.lineTo(x2, y2); g.stroke();
        g.strokeStyle = shade(col, 1); g.lineWidth = scale * width; g.beginPath(); g.moveTo(x1, y1); g.lineTo(x2, y2); g.stroke();
      } });
      const ball = (q, r, col) => shapes.push({ d: depth(q), f: () => {
        const [x, y] = proj(q);
        g.fillStyle = shade(col, 0.55); g.beginPath(); g.arc(x, y, scale * r + 1, 0, 7); g.fill();
        g.fillStyle = shade(col, 1); g.beginPath(); g.arc(x, y, scale * r, 0, 7); g.fill();
      } });
      // Torso and pelvis as thick bars between the shoulders' and hips' midpoints.
      const shMid = mid(p[L.lsh], p[L.rsh]), hipMid = mid(p[L.lhip], p[L.rhip]);
      bar(shMid, hipMid, 0.1, TORSO);
      bar(p[L.lsh], p[L.rsh], 0.05, TORSO);
      bar(p[L.lhip], p[L.rhip], 0.05, TORSO.map((v) => v * 0.9));
      bar(p[L.neck], p[L.head], 0.03, TRIM);
      ball(p[L.head], 0.046, TORSO);
      for (const [s, col] of [["l", LEFT], ["r", RIGHT]]) {
        const q = (n) => p[L[s + n]];
        ball(q("sh"), 0.024, col.map((v) => v * 0.8));
        bar(q("sh"), q("el"), 0.028, col); bar(q("el"), q("ha"), 0.024, col);
        ball(q("el"), 0.009, [40, 44, 52]);
        bar(q("hip"), q("kn"), 0.036, col); bar(q("kn"), q("an"), 0.032, col);
        ball(q("kn"), 0.01, [40, 44, 52]);
        bar(q("an"), q("so"), 0.03, col.map((v) => v * 0.7));
      }
      shapes.sort((a, b) => b.d - a.d);
      for (const s of shapes) s.f();
      g.fillStyle = "rgb(30,34,40)"; g.font = "12px sans-serif"; g.fillText(view, w * 0.5 * panel + 6, h - 6);
    }
    g.fillStyle = "rgb(30,34,40)"; g.font = "bold 17px sans-serif"; g.fillText(title, 6, 19);
    g.font = "14px sans-serif"; const t = "t = " + time.toFixed(2) + " s";
    g.fillText(t, w - g.measureText(t).width - 6, 18);
  }
};

// Shows the robot's answer to an event: plays the motion (a lexicon sign, or the right hand
// tracing the seen fingertip path of a gesture that is no sign), or says why it stays still.
Mudra.answer = function (robot, noteEl, answer) {
  if (!answer) return;
  if (answer.kind === "moves") {
    robot.play(answer);
    noteEl.textContent = "HOAP-2 imitating " + answer.gesture + (answer.note ? ": it " + answer.note : "");
  }
  else if (answer.kind === "traces") {
    robot.play(answer);
    noteEl.textContent = answer.gesture + " is no lexicon sign: the HOAP-2 " + answer.note + " with its right hand";
  }
  else if (answer.kind === "not_in_lexicon") noteEl.textContent = answer.note + " (the robot stays still).";
  else noteEl.textContent = "unknown gesture: the robot stays still";
};

// The models list as a <select>.
Mudra.fillModels = function (select, names, current) {
  select.replaceChildren(...names.map((n) => Mudra.el("option", { value: n, text: n })));
  if (names.includes(current)) select.value = current;
};
