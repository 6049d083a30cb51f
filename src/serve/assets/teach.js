// The Teach page: takes recorded from the camera, a model trained on them, recognised at once,
// saved and downloaded.
"use strict";

(function () {
  const $ = (id) => document.getElementById(id);
  const state = window.mudra = { kind: "sign", tracker: null, takes: {}, trained: false, saved: null, events: [], errors: [], lastLabel: null, recording: false };
  const thumbs = {};  // gesture -> [data URL], in the server's order
  let pendingThumb = null;  // the last take's picture, kept once the server keeps the take
  const ROBOT_NOTE = {
    sign: "A sign taught with the body tracker is signed back by the HOAP-2 as its takes taught it (their arms, " +
      "averaged); taught from whole frames, it has no motion and the robot does not move for it.",
    pointing: "A taught pointing gesture is not in the HOAP-2's lexicon: the robot traces the seen fingertip " +
      "path with its right hand.",
  };
  const camera = new Mudra.Camera($("video"), $("camera"), 320, 240);
  let ws = null, robot = null;
  const sight = new Mudra.Sight();
  camera.overlay = (g) => {
    sight.draw(g, 320, 240);
    if (!state.recording) return;
    g.strokeStyle = "#c23b3b"; g.lineWidth = 8; g.strokeRect(4, 4, 312, 232);
  };
  const send = (o) => ws.send(JSON.stringify(o));

  // What is taught: chosen before the first take, fixed while the server keeps takes.
  function drawKind() {
    for (const r of document.querySelectorAll("input[name=kind]")) r.checked = r.value === state.kind;
    const fixed = Object.keys(state.takes).length > 0 || state.recording;
    $("kind").disabled = fixed;
    // Which tracker follows a take: for pointing the hybrid (hand landmarks) or the classical
    // one; for signs the holistic one (body and both hands) where its models are installed.
    const what = state.kind === "pointing" ? "the hand" : "the body and both hands";
    const followed = state.tracker ? ` The ${state.tracker} tracker follows ${what}.` : "";
    const signs = state.kind === "sign" && state.tracker ? "signs (the body and both hands)" : "signs (whole frames)";
    $("kind-note").textContent = (fixed
      ? `Teaching ${state.kind === "pointing" ? "pointing gestures (the fingertip's path)" : signs}: ` +
        "delete every take to change it."
      : "Choose before the first take; it is fixed once takes exist.") + followed;
    if (!state.lastLabel) $("robot-note").textContent = ROBOT_NOTE[state.kind];
  }
  for (const r of document.querySelectorAll("input[name=kind]")) {
    r.onchange = () => { if (r.checked && ws) send({ cmd: "teach", kind: r.value }); };
  }

  function drawTakes() {
    const div = $("takes");
    div.replaceChildren();
    for (const [g, n] of Object.entries(state.takes)) {
      const row = Mudra.el("div", { class: "takes" }, Mudra.el("b", { text: `${g} (${n})` }));
      for (let i = 0; i < n; i++) {
        const del = Mudra.el("button", { text: "delete" });
        del.onclick = () => { (thumbs[g] || []).splice(i, 1); send({ cmd: "take_delete", gesture: g, index: i }); };
        const src = (thumbs[g] || [])[i];
        row.append(Mudra.el("div", { class: "take" }, src ? Mudra.el("img", { src }) : "", `take ${i + 1}`, Mudra.el("br"), del));
      }
      div.append(row);
    }
  }

  function onMessage(msg) {
    if (msg.type === "hello") {
      if (!robot) robot = new Mudra.Robot($("robot"), msg.rest_pose);
    } else if (msg.type === "frame") {
      $("phase").textContent = msg.recording ? "recording" : msg.phase;
      $("phase").className = "phase " + (msg.recording ? "moving" : msg.phase);
      $("rates").textContent = `${msg.dropped} dropped`;
      sight.frame(msg, state);
    } else if (msg.type === "take") {
      state.takes = msg.takes; state.kind = msg.kind; state.tracker = msg.tracker || null;
      if (msg.last && pendingThumb && pendingThumb.gesture === msg.last.gesture) {
        (thumbs[msg.last.gesture] = thumbs[msg.last.gesture] || []).push(pendingThumb.src);
      }
      pendingThumb = null;
      if (msg.last) $("error").textContent = "";
      drawTakes(); drawKind();
    } else if (msg.type === "trained") {
      state.trained = true; state.takes = msg.takes;
      $("trained").textContent = `trained on ${Object.keys(msg.takes).join(", ")}` +
        (msg.rejects ? "" : " (fewer than three takes a gesture: it will not say unknown)") + ". Make a gesture now.";
    } else if (msg.type === "saved") {
      state.saved = msg.name;
      const a = $("download"); a.href = msg.download; a.textContent = `download ${msg.name}.json`; a.setAttribute("download", msg.name + ".json");
    } else if (msg.type === "event") {
      state.events.push({ label: msg.label, reason: msg.reason, robot: msg.robot ? msg.robot.kind : null }); state.lastLabel = msg.label;
      sight.event(msg);
      const unknown = msg.label === null;
      $("last-label").textContent = unknown ? "unknown gesture" : msg.label;
      $("last-label").className = "label" + (unknown ? " unknown" : "");
      $("last-reason").textContent = unknown ? msg.reason : "";
      Mudra.drawBars($("bars"), msg.scores, msg.lower_is_better);
      if (robot) Mudra.answer(robot, $("robot-note"), msg.robot);
    } else if (msg.type === "error") {
      state.errors.push(msg.message); $("error").textContent = msg.message;
      // A refused take (too short, no hand followed) has no picture to keep.
      pendingThumb = null;
      drawKind();
    }
  }

  // A countdown, then `seconds` of frames as one take of `gesture`.
  state.record = function (gesture, seconds, countdown) {
    return new Promise((resolve) => {
      let n = countdown === undefined ? 3 : countdown;
      const tick = () => {
        if (n > 0) { $("countdown").textContent = n; n -= 1; setTimeout(tick, 1000); return; }
        $("countdown").textContent = "";
        state.recording = true;
        send({ cmd: "take_start", gesture });
        drawKind();
        setTimeout(() => { pendingThumb = { gesture, src: $("camera").toDataURL("image/jpeg", 0.6) }; }, seconds * 500);
        setTimeout(() => { state.recording = false; send({ cmd: "take_end" }); resolve(); }, seconds * 1000);
      };
      tick();
    });
  };

  drawKind();
  $("record").onclick = () => state.record($("gesture").value.trim(), +$("seconds").value);
  $("train").onclick = () => send({ cmd: "train" });
  $("save").onclick = () => send({ cmd: "save", name: $("name").value.trim() });
  camera.start().then(() => {
    ws = Mudra.connect(null, onMessage, (s) => { $("status").textContent = s; });
    // A reloaded page may keep its choice: the new connection's teacher is told it.
    ws.addEventListener("open", () => {
      const r = document.querySelector("input[name=kind]:checked");
      if (r && r.value !== "sign") send({ cmd: "teach", kind: r.value });
    });
    camera.send(ws, 30);
  }, (e) => { $("error").textContent = "no camera: " + e.message; state.errors.push(e.message); });
})();
