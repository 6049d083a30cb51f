// The Files page: a video uploaded, recognised and tracked by the server.
"use strict";

(function () {
  const $ = (id) => document.getElementById(id);
  const state = window.mudra = { result: null, error: null, busy: false };
  let robot = null;

  // The models offered (protocol::ModelList).
  fetch("/api/models").then((r) => r.json()).then((list) => {
    Mudra.fillModels($("model"), list.models.map((entry) => entry.name), list.default);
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
      let body = null;
      try { body = JSON.parse(text); } catch (_) { /* not JSON: said below */ }
      if (!r.ok) {
        // A refusal (protocol::HttpError), or a proxy's page that is not JSON.
        const failure = body || { error: text };
        throw new Error(failure.error || r.statusText);
      }
      if (!body) throw new Error("the server's answer is not JSON: " + text.slice(0, 200));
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

  // The upload's recognition (protocol::Recognised).
  function show(body) {
    const unknown = body.label === null;
    $("label").textContent = unknown ? "unknown gesture" : body.label;
    $("label").className = "label" + (unknown ? " unknown" : "");
    $("reason").textContent = unknown ? body.verdict : "";
    Mudra.drawBars($("bars"), body.ranked, body.lower_is_better);
    $("timing").textContent = `decoding ${body.decode_ms.toFixed(0)} ms, features ${body.feature_ms.toFixed(0)} ms, classification ${body.classify_ms.toFixed(2)} ms (${body.features})`;
    if (body.overlay_gif) $("overlay").src = "data:image/gif;base64," + body.overlay_gif;
    const track = body.track;
    $("track-note").textContent = track ? `tracker: ${track.status.replace("_", " ")}, ${track.frames.length} frames at ${track.fps.toFixed(1)} fps, path of ${track.path.length} points` +
      (body.overlay_error ? "; " + body.overlay_error : "") : (body.track_error || "");
    if (!robot) robot = new Mudra.Robot($("robot"), body.rest_pose);
    Mudra.answer(robot, $("robot-note"), body.robot);
  }

  $("go").onclick = recognise;
  $("file").onchange = recognise;
})();
