// The play page: long-polls JPEG frames, posts the input (held buttons, presses, mouse movement) in batches.
// Why not WebSockets: waitress, which serves the app, speaks plain HTTP/1.1 (docs/web.md).
(() => {
  "use strict";
  const root = document.getElementById("play");
  if (!root) return;
  const $ = (id) => document.getElementById(id);
  const csrf = document.querySelector('meta[name="csrf-token"]').content;
  const task = root.dataset.task, episode = +root.dataset.episode, base = +root.dataset.base;
  const KEYS = {
    KeyW: "forward", KeyS: "back", KeyA: "left", KeyD: "right", Space: "jump",
    ShiftLeft: "sneak", ShiftRight: "sneak", ControlLeft: "sprint", ControlRight: "sprint",
    KeyE: "inventory", KeyQ: "drop", KeyF: "swapHands", Escape: "ESC",
  };
  for (let i = 1; i <= 9; i++) KEYS["Digit" + i] = "hotbar." + i;
  const MOUSE = { 0: "attack", 1: "pickItem", 2: "use" };
  const DEG_PER_PX = 0.15;            // mouse movement to camera degrees (about Minecraft's default sensitivity)
  const STORE = "evalapp.play." + task;

  let sid = null, tab = null, running = false, finishing = false, step = -1, seq = 0, slot = 1;
  const held = new Set(), pressed = new Set();
  let dpitch = 0, dyaw = 0, posting = false, dirty = false;
  const sentAt = new Map();          // input seq -> time it was posted
  const latencies = [];
  window.playStats = { latencies, frames: 0 };

  const status = (text, bad) => { $("status").textContent = text; $("status").classList.toggle("bad", !!bad); };

  async function api(path, body) {
    const r = await fetch(path, { method: body === undefined ? "GET" : "POST", credentials: "same-origin",
      headers: { "Content-Type": "application/json", "Accept": "application/json", "X-CSRFToken": csrf },
      body: body === undefined ? undefined : JSON.stringify(body) });
    const data = await r.json().catch(() => ({ message: r.statusText }));
    if (!r.ok) throw Object.assign(new Error(data.message || r.statusText), { status: r.status });
    return data;
  }

  function show(meta) {
    $("level").textContent = meta.level;
    $("level-name").textContent = meta.level === 0 ? "none of the below" : meta.level_name;
    $("time-left").textContent = meta.seconds_left.toFixed(1);
    $("step").textContent = meta.step;
    document.querySelectorAll("#rubric li").forEach((li) => li.classList.toggle("reached", +li.dataset.level > 0 && +li.dataset.level <= meta.level));
    slot = meta.hotbar;
  }

  function setRunning(on) {
    running = on;
    $("start").disabled = on;
    $("finish").disabled = !on;
    $("discard").disabled = !on;
    if ($("mode")) $("mode").disabled = on;
    $("overlay").hidden = on;
  }

  function ended(meta) {
    setRunning(false);
    sessionStorage.removeItem(STORE);
    sid = null;
    if (document.pointerLockElement) document.exitPointerLock();
    if (meta && meta.result) saved(meta.result);
    else if (meta && meta.state === "discarded") status(meta.message || "Discarded: nothing was stored.");
  }

  function saved(r) {
    const what = r.mode === "video" ? `HUMAN video #${r.video_id}` : `the reference video of ${r.reference}`;
    status(`Saved ${what}: ${r.frames} frames, level ${r.level}/${r.max_level}` +
           (r.success ? " (success)" : "") + ".");
    $("overlay").textContent = "Saved. Start again to play another episode.";
    $("overlay").hidden = false;
  }

  async function frames() {
    const img = $("frame");
    while (running && sid) {
      let r;
      try {
        r = await fetch(`/api/play/${sid}/frame?tab=${encodeURIComponent(tab)}&after=${step}`,
                        { cache: "no-store", credentials: "same-origin", headers: { Accept: "application/json" } });
      } catch (e) { status("Connection lost; retrying…", true); await new Promise((ok) => setTimeout(ok, 500)); continue; }
      if (!r.ok) {
        const data = await r.json().catch(() => ({}));
        status(data.message || r.statusText, true);
        setRunning(false);
        if (r.status === 410) { sessionStorage.removeItem(STORE); sid = null; }
        return;
      }
      const meta = JSON.parse(r.headers.get("X-Play"));
      const url = URL.createObjectURL(await r.blob());
      const now = performance.now();
      img.onload = () => URL.revokeObjectURL(url);
      img.src = url;
      if (meta.step !== step) window.playStats.frames++;
      for (const [s, t] of sentAt) {  // the first frame made with each input: its latency
        if (s <= meta.input_seq) { latencies.push(now - t); sentAt.delete(s); }
      }
      if (latencies.length > 400) latencies.splice(0, latencies.length - 400);
      const recent = latencies.slice(-40).sort((a, b) => a - b);
      if (recent.length) $("latency").textContent = `latency ${Math.round(recent[recent.length >> 1])} ms`;
      step = meta.step;
      show(meta);
      if (meta.state !== "running" && meta.state !== "finishing") return ended(meta);
      if (meta.paused) status("Paused: the world waits while this page is away.");
    }
  }

  async function send() {
    if (!running || finishing || posting || !dirty) return;
    posting = true; dirty = false;
    const action = { camera: [dpitch, dyaw] };
    for (const b of held) action[b] = 1;
    const body = { tab, seq: ++seq, action, pressed: [...pressed] };
    dpitch = dyaw = 0; pressed.clear();
    sentAt.set(seq, performance.now());
    try { await api(`/api/play/${sid}/input`, body); }
    catch (e) { status(e.message, true); if (e.status === 410 || e.status === 409) setRunning(false); }
    finally { posting = false; if (dirty) send(); }
  }
  setInterval(send, 25);
  const changed = () => { dirty = true; send(); };

  const captured = () => running && (document.pointerLockElement === $("screen") || document.activeElement === $("screen"));
  function down(button) { if (!held.has(button)) { held.add(button); pressed.add(button); changed(); } }
  function up(button) { if (held.delete(button)) changed(); }

  document.addEventListener("keydown", (e) => {
    const b = KEYS[e.code];
    if (!b || !captured()) return;
    e.preventDefault();
    if (!e.repeat) down(b);
    if (b.startsWith("hotbar.")) slot = +b.slice(7);
  });
  document.addEventListener("keyup", (e) => { const b = KEYS[e.code]; if (b) { up(b); } });
  const screen = $("screen");
  screen.addEventListener("contextmenu", (e) => e.preventDefault());
  screen.addEventListener("mousedown", (e) => {
    if (!running) return;
    screen.focus();
    if (document.pointerLockElement !== screen) { screen.requestPointerLock(); }
    const b = MOUSE[e.button];
    if (b) { e.preventDefault(); down(b); }
  });
  document.addEventListener("mouseup", (e) => { const b = MOUSE[e.button]; if (b) up(b); });
  document.addEventListener("mousemove", (e) => {
    if (!running || document.pointerLockElement !== screen) return;
    dpitch += e.movementY * DEG_PER_PX; dyaw += e.movementX * DEG_PER_PX; dirty = true;
  });
  screen.addEventListener("wheel", (e) => {
    if (!captured()) return;
    e.preventDefault();
    slot = ((slot - 1 + (e.deltaY > 0 ? 1 : -1) + 9) % 9) + 1;
    pressed.add("hotbar." + slot); changed();
  }, { passive: false });
  const releaseAll = () => { if (held.size) { held.clear(); changed(); } };
  document.addEventListener("pointerlockchange", () => {
    if (document.pointerLockElement !== screen && running) { pressed.add("ESC"); releaseAll(); changed(); }
  });
  window.addEventListener("blur", releaseAll);
  document.addEventListener("visibilitychange", () => { if (document.hidden) releaseAll(); });

  function begin(data) {
    sid = data.session; tab = data.tab; step = -1; seq = 0; finishing = false;
    sessionStorage.setItem(STORE, sid);
    setRunning(true);
    status(data.mode === "reference" ? "Playing: this episode will become the task's reference video for GROOT."
                                     : "Playing: this episode will become a HUMAN video.");
    screen.focus();
    frames();
  }

  $("start").addEventListener("click", async () => {
    try {
      begin(await api("/api/play/start", { task, episode, base, mode: $("mode") ? $("mode").value : "video" }));
    } catch (e) { status(e.message, true); }
  });
  $("finish").addEventListener("click", async () => {
    $("finish").disabled = true;
    status("Saving…");
    finishing = true;  // no input after this: the episode ends with what the world has taken in
    try { const r = await api(`/api/play/${sid}/finish`, { tab }); ended({ result: r }); }
    catch (e) { status(e.message, true); $("finish").disabled = !running; }
    finally { finishing = false; }
  });
  $("discard").addEventListener("click", async () => {
    if (!confirm("Discard this episode? Nothing of it will be stored.")) return;
    try { ended(await api(`/api/play/${sid}/discard`, { tab })); } catch (e) { status(e.message, true); }
  });
  $("fullscreen").addEventListener("click", async () => {
    await screen.requestFullscreen().catch(() => {});
    if (navigator.keyboard && navigator.keyboard.lock) navigator.keyboard.lock().catch(() => {});
  });

  // An unfinished episode of this player (another tab, a reload): offer to resume or discard it.
  (async () => {
    const lost = sessionStorage.getItem(STORE);
    try {
      const { session } = await api("/api/play/mine");
      if (session) {
        $("overlay").innerHTML = "";
        const p = document.createElement("p");
        p.textContent = `You have an unfinished episode: ${session.task}, episode ${session.episode}, ` +
                        `step ${session.step}/${session.steps}.`;
        const resume = Object.assign(document.createElement("button"), { className: "button primary", textContent: "Resume" });
        const drop = Object.assign(document.createElement("button"), { className: "button", textContent: "Discard it" });
        resume.onclick = async () => { try { begin(await api(`/api/play/${session.session}/resume`, {})); } catch (e) { status(e.message, true); } };
        drop.onclick = async () => {
          try { const t = await api(`/api/play/${session.session}/resume`, {});
                await api(`/api/play/${session.session}/discard`, { tab: t.tab });
                status("Discarded: nothing of that episode was stored."); $("overlay").textContent = "Press Start to begin"; $("start").disabled = false; }
          catch (e) { status(e.message, true); }
        };
        $("overlay").append(p, resume, " ", drop);
        $("start").disabled = true;
      } else if (lost) {
        sessionStorage.removeItem(STORE);
        try {
          const old = await api(`/api/play/${lost}`);
          if (old.state === "discarded") status(old.message, true);
        } catch (e) { status(e.message, true); }  // 410: lost when the server restarted
      }
    } catch (e) { status(e.message, true); }
  })();
})();
