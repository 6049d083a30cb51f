// The Live page: the camera to the engine, every frame's cue back, each gesture's label, scores
// and the HOAP-2's imitation.
"use strict";

(function () {
  const $ = (id) => document.getElementById(id);
  const params = new URLSearchParams(location.search);
  const W = +params.get("width") || 320, H = +params.get("height") || 240, FPS = Math.min(30, +params.get("fps") || 30);
  // What the page has seen, for people and for the browser tests.
  const state = window.mudra = { frames: 0, dropped: 0, limited: 0, events: [], errors: [], lastLabel: null, ms: [] };
  let robot = null, ws = null, phase = "idle", lastFps = { t: performance.now(), n: 0, fps: 0 };
  const camera = new Mudra.Camera($("video"), $("camera"), W, H);
  const sight = new Mudra.Sight();
  camera.overlay = (g) => {
    sight.draw(g, W, H);
    // The segmentation's state on the picture: a frame around it while a movement is under way.
    if (phase === "idle") return;
    g.strokeStyle = phase === "moving" ? "#e47628" : "#3474d6"; g.lineWidth = 6;
    g.strokeRect(3, 3, W - 6, H - 6);
  };

  function onMessage(m) {
    if (m.type === "hello") {
      Mudra.fillModels($("model"), m.models, m.model);
      $("classes").textContent = "classes of " + m.model + ": " + m.classes.join(", ");
      if (!robot) robot = new Mudra.Robot($("robot"), m.rest_pose);
      state.model = m.model;
    } else if (m.type === "frame") {
      state.frames += 1; state.dropped = m.dropped; state.limited = m.limited;
      state.ms.push(m.ms); if (state.ms.length > 100) state.ms.shift();
      phase = m.phase;
      sight.frame(m, state);
      const sent = camera.sentAt.get(m.seq);
      if (sent !== undefined) { state.rtt = performance.now() - sent; camera.sentAt.delete(m.seq); }
      $("phase").textContent = m.phase; $("phase").className = "phase " + m.phase;
      $("motion").style.width = Math.min(100, 400 * (m.motion || 0)).toFixed(0) + "%";
      lastFps.n += 1;
      const now = performance.now();
      if (now - lastFps.t > 1000) { lastFps.fps = lastFps.n * 1000 / (now - lastFps.t); lastFps = { t: now, n: 0, fps: lastFps.fps }; }
      $("rates").textContent = `${lastFps.fps.toFixed(0)} frames/s processed, ${m.dropped} dropped by the server, ` +
        `${m.ms.toFixed(1)} ms a frame` + (state.rtt ? `, ${state.rtt.toFixed(0)} ms round trip` : "");
    } else if (m.type === "event") {
      state.events.push({ label: m.label, reason: m.reason, start: m.start, end: m.end });
      state.lastLabel = m.label;
      sight.event(m);
      const unknown = m.label === null;
      $("last-label").textContent = unknown ? "unknown gesture" : m.label;
      $("last-label").className = "label" + (unknown ? " unknown" : "");
      $("last-reason").textContent = unknown ? m.reason : `${m.start.toFixed(2)}-${m.end.toFixed(2)} s, answered ${m.latency_ms.toFixed(0)} ms after the hand stopped`;
      Mudra.drawBars($("bars"), m.scores, m.lower_is_better);
      const li = Mudra.el("li", {}, Mudra.el("b", { class: unknown ? "unknown" : "", text: unknown ? "unknown" : m.label }),
        `${m.start.toFixed(1)}-${m.end.toFixed(1)} s` + (unknown ? ": " + m.reason : ""));
      $("events").prepend(li);
      if (robot) Mudra.answer(robot, $("robot-note"), m.robot);
    } else if (m.type === "error") {
      state.errors.push(m.message);
      $("error").textContent = m.message;
    }
  }

  function open(model) {
    if (ws) { ws.onclose = null; ws.close(); }
    ws = Mudra.connect(model, onMessage, (s) => { $("status").textContent = s; });
    camera.stop();
    camera.send(ws, FPS);
  }

  $("model").onchange = () => ws.send(JSON.stringify({ cmd: "model", name: $("model").value }));
  camera.start().then(() => open(params.get("model")), (e) => {
    $("error").textContent = "no camera: " + e.message + " (allow the camera for this page, or use Files)";
    state.errors.push("camera: " + e.message);
  });
})();
