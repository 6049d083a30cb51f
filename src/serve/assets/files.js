// The Files page: a video uploaded, recognised and tracked by the server.
"use strict";

(function () {
  const $ = (id) => document.getElementById(id);
  const state = window.mudra = { result: null, error: null, busy: false };
  let robot = null;

  fetch("/api/models").then((r) => r.json()).then((m) => {
    Mudra.fillModels($("model"), m.models.map((x) => x.name), m.default);
  });

  async function recognise() {
    const file = $("file").files[0];
    $("error").textContent = "";
    if (!file) { $("error").textContent = "choose a video file first"; return; }
    state.busy = true; state.error = null; state.result = null;
    $("status").textContent = `sending ${(file.size / 1e6).toFixed(1)} MB...`;
    try {
      const r = await fetch("/api/recognize?model=" + encodeURIComponent($("model").value), { method: "POST", body: file });
      const text = await r.text();
      let body;
      try { body = JSON.parse(text); } catch (_) { body = { error: text || r.statusText }; }
      if (!r.ok) throw new Error(body.error || r.statusText);
      show(body);
      state.result = body;
      $("status").textContent = "done";
    } catch (e) {
      state.error = e.message;
      $("error").textContent = e.message;
      $("status").textContent = "failed";
    }
    state.busy = false;
  }

  function show(b) {
    const unknown = b.label === null;
    $("label").textContent = unknown ? "unknown gesture" : b.label;
    $("label").className = "label" + (unknown ? " unknown" : "");
    $("reason").textContent = unknown ? b.verdict : "";
    Mudra.drawBars($("bars"), b.ranked, b.lower_is_better);
    $("timing").textContent = `decoding ${b.decode_ms.toFixed(0)} ms, features ${b.feature_ms.toFixed(0)} ms, classification ${b.classify_ms.toFixed(2)} ms (${b.features})`;
    if (b.overlay_gif) $("overlay").src = "data:image/gif;base64," + b.overlay_gif;
    const t = b.track;
    $("track-note").textContent = t ? `tracker: ${t.status.replace("_", " ")}, ${t.frames.length} frames at ${t.fps.toFixed(1)} fps, path of ${t.path.length} points` +
      (b.overlay_error ? "; " + b.overlay_error : "") : (b.track_error || "");
    if (!robot) robot = new Mudra.Robot($("robot"), b.rest_pose);
    Mudra.answer(robot, $("robot-note"), b.robot);
  }

  $("go").onclick = recognise;
  $("file").onchange = recognise;
})();
