// The Live page: the camera to the engine, every frame's cue back, each gesture's label, scores
// and the HOAP-2's imitation.
"use strict";

(function () {
  const $ = (id) => document.getElementById(id);
  const params = new URLSearchParams(location.search);
  const W = +params.get("width") || 320, H = +params.get("height") || 240, FPS = Math.min(30, +params.get("fps") || 30);
  // What the page has seen, for people and for the browser tests.
  const state = window.mudra = { frames: 0, dropped: 0, limited: 0, events: [], errors: [], lastLabel: null, ms: [] };
  let robot = null, ws = null, copyAsked = false, phase = "idle", lastFps = { t: performance.now(), n: 0, fps: 0 };
  // The HOAP-2's animation, for the browser tests: the motion last played, the frame shown, the
  // motions played and the frames of them drawn.
  Object.defineProperty(state, "robot", { enumerable: true, get: () => robot && {
    gesture: robot.motion ? robot.motion.gesture : null, frame: robot.frame,
    frames: robot.motion ? robot.motion.frames.length : 0, plays: robot.plays, drawn: robot.drawn, playing: robot.playing,
    copied: robot.copied } });
  const camera = new Mudra.Camera($("video"), $("camera"), W, H);
  const sight = new Mudra.Sight();
  camera.overlay = (g) => {
    sight.draw(g, W, H);
    // The segmentation's state on the picture: a frame around it while a movement is under way.
    if (phase === "idle") return;
    g.strokeStyle = phase === "moving" ? "#e47628" : "#3474d6"; g.lineWidth = 6;
    g.strokeRect(3, 3, W - 6, H - 6);
  };

  function onMessage(msg) {
    if (msg.type === "hello") {
      Mudra.fillModels($("model"), msg.models, msg.model);
      $("classes").textContent = "classes of " + msg.model + ": " + msg.classes.join(", ");
      if (!robot) robot = new Mudra.Robot($("robot"), msg.rest_pose);
      state.model = msg.model;
      // Copying is asked for once, where the server can: the checkbox says no afterwards.
      if (msg.copies && !copyAsked) { copyAsked = true; ws.send(JSON.stringify({ cmd: "copy", on: true })); }
      state.copying = msg.copying;
      $("copy").checked = msg.copying; $("copy").disabled = !msg.copies;
      $("copy-note").textContent = msg.copies ? "off for the lexicon's motions alone" : "needs the body models: run scripts/fetch-models.sh";
    } else if (msg.type === "frame") {
      state.frames += 1; state.dropped = msg.dropped; state.limited = msg.limited;
      state.ms.push(msg.ms); if (state.ms.length > 100) state.ms.shift();
      state.bodyDrawn = sight.bodyDrawn;
      phase = msg.phase;
      sight.frame(msg, state);
      if (robot && msg.robot_pose) {
        robot.pose(msg.robot_pose.points, msg.robot_pose.t);
        state.copyMs = msg.robot_pose.delay_ms;
      }
      const sent = camera.sentAt.get(msg.seq);
      if (sent !== undefined) { state.rtt = performance.now() - sent; camera.sentAt.delete(msg.seq); }
      $("phase").textContent = msg.phase; $("phase").className = "phase " + msg.phase;
      $("motion").style.width = Math.min(100, 400 * (msg.motion || 0)).toFixed(0) + "%";
      lastFps.n += 1;
      const now = performance.now();
      if (now - lastFps.t > 1000) { lastFps.fps = lastFps.n * 1000 / (now - lastFps.t); lastFps = { t: now, n: 0, fps: lastFps.fps }; }
      $("rates").textContent = `${lastFps.fps.toFixed(0)} frames/s processed, ${msg.dropped} dropped by the server, ` +
        `${msg.ms.toFixed(1)} ms a frame` + (state.rtt ? `, ${state.rtt.toFixed(0)} ms round trip` : "");
    } else if (msg.type === "event") {
      state.events.push({ label: msg.label, reason: msg.reason, start: msg.start, end: msg.end, robot: msg.robot ? msg.robot.kind : null,
        bodyFrames: msg.body ? msg.body.frames.length : 0 });
      state.lastLabel = msg.label;
      sight.event(msg);
      const unknown = msg.label === null;
      $("last-label").textContent = unknown ? "unknown gesture" : msg.label;
      $("last-label").className = "label" + (unknown ? " unknown" : "");
      $("last-reason").textContent = unknown ? msg.reason : `${msg.start.toFixed(2)}-${msg.end.toFixed(2)} s, answered ${msg.latency_ms.toFixed(0)} ms after the hand stopped`;
      Mudra.drawBars($("bars"), msg.scores, msg.lower_is_better);
      const li = Mudra.el("li", {}, Mudra.el("b", { class: unknown ? "unknown" : "", text: unknown ? "unknown" : msg.label }),
        `${msg.start.toFixed(1)}-${msg.end.toFixed(1)} s` + (unknown ? ": " + msg.reason : ""));
      $("events").prepend(li);
      if (robot) Mudra.answer(robot, $("robot-note"), msg.robot);
    } else if (msg.type === "error") {
      state.errors.push(msg.message);
      $("error").textContent = msg.message;
    }
  }

  function open(model) {
    if (ws) { ws.onclose = null; ws.close(); }
    copyAsked = false;
    ws = Mudra.connect(model, onMessage, (s) => { $("status").textContent = s; });
    camera.stop();
    camera.send(ws, FPS);
  }

  $("model").onchange = () => ws.send(JSON.stringify({ cmd: "model", name: $("model").value }));
  $("copy").onchange = () => ws.send(JSON.stringify({ cmd: "copy", on: $("copy").checked }));
  camera.start().then(() => open(params.get("model")), (e) => {
    $("error").textContent = "no camera: " + e.message + " (allow the camera for this page, or use Files)";
    state.errors.push("camera: " + e.message);
  });
})();
