// The judging page: two videos driven by one master clock, judgments sent without a page reload.
//
// Why a master clock: two <video> elements started together drift apart (decode stalls, rate
// rounding, buffering). One clock (position + wall time + rate) is the truth; every animation
// frame each video is nudged toward it (playbackRate trimmed for small drift, a hard seek for
// large drift), playback holds while either video is buffering, and a seek of either video (or
// of the shared seek bar) moves the clock, so both follow.
"use strict";

(function () {
  const root = document.getElementById("judge");
  if (!root) return;
  const NEXT_URL = root.dataset.nextUrl;
  const POST_URL = root.dataset.postUrl;
  const CSRF = (document.querySelector('meta[name="csrf-token"]') || {}).content || "";
  const RATES = [1, 2, 4];
  const HARD_DRIFT_S = 0.25;   // beyond this, seek the lagging video
  const SOFT_DRIFT_S = 0.03;   // beyond this, trim its playbackRate
  const $ = (id) => document.getElementById(id);

  const videos = { left: $("video-left"), right: $("video-right") };
  const ui = {
    title: $("task-title"), description: $("task-description"), rubric: $("rubric"),
    play: $("play"), seek: $("seek"), time: $("time"), done: $("done"), status: $("status"),
    levels: { left: $("levels-left"), right: $("levels-right") },
    buttons: { left: $("btn-left"), right: $("btn-right"), tie: $("btn-tie"), both_bad: $("btn-both_bad") },
    empty: $("empty"), emptyMessage: $("empty-message"),
    extra: $("extra"), criteria: $("criteria"), reasonBox: $("reason-box"), reason: $("reason"),
  };

  let current = null;            // the /api/next answer being judged
  let levels = { left: null, right: null };
  let watched = { left: 0, right: 0 };
  let answers = {};              // per-criterion answers: question -> left | right | same
  let shownAt = 0;               // when this pair was shown (the study's seconds rule; the server counts its own)
  let watchOk = true;            // the study's watch rule is met for this pair
  let busy = false;              // a POST or a load is in flight
  const clock = { playing: false, pos0: 0, t0: 0, rate: 1, holding: false };
  const lastSet = { left: -1, right: -1 };  // what we last assigned to currentTime (to tell our seeks from others')
  let seekDragging = false;      // the user is dragging the seek bar: don't move it under their pointer

  // ------------------------------------------------------------------ clock
  function duration() {
    const d = Math.max(videos.left.duration || 0, videos.right.duration || 0);
    return isFinite(d) ? d : 0;
  }
  function masterTime(now) {
    if (!clock.playing || clock.holding) return clock.pos0;
    return Math.min(clock.pos0 + ((now - clock.t0) / 1000) * clock.rate, duration());
  }
  function rebase(pos, now) { clock.pos0 = pos; clock.t0 = now; }

  function setVideoTime(side, t) {
    const v = videos[side];
    const d = v.duration || 0;
    const target = Math.max(0, Math.min(t, d ? d - 0.001 : t));
    lastSet[side] = target;
    try { v.currentTime = target; } catch (e) { /* not loaded yet */ }
  }

  function seekAll(t) {
    const now = performance.now();
    t = Math.max(0, Math.min(t, duration()));
    rebase(t, now);
    setVideoTime("left", t);
    setVideoTime("right", t);
    render(t);
  }

  function play() {
    if (!current) return;
    const now = performance.now();
    let pos = masterTime(now);
    if (pos >= duration() - 0.05) pos = 0;  // play at the end restarts
    clock.playing = true;
    rebase(pos, now);
    for (const side of ["left", "right"]) {
      setVideoTime(side, pos);
      videos[side].playbackRate = clock.rate;
      const p = videos[side].play();
      if (p && p.catch) p.catch(() => {});
    }
    ui.play.innerHTML = "&#10074;&#10074;";
    ui.play.setAttribute("aria-label", "Pause");
  }

  function pause() {
    const now = performance.now();
    rebase(masterTime(now), now);
    clock.playing = false;
    clock.holding = false;
    videos.left.pause();
    videos.right.pause();
    ui.play.innerHTML = "&#9654;";
    ui.play.setAttribute("aria-label", "Play");
  }

  function togglePlay() { clock.playing ? pause() : play(); }

  function setRate(rate) {
    const now = performance.now();
    rebase(masterTime(now), now);
    clock.rate = rate;
    for (const side of ["left", "right"]) videos[side].playbackRate = rate;
    document.querySelectorAll(".speed").forEach((b) => b.classList.toggle("active", Number(b.dataset.rate) === rate));
  }

  function fmt(t) {
    const m = Math.floor(t / 60), s = t - m * 60;
    return `${m}:${s.toFixed(1).padStart(4, "0")}`;
  }
  function render(t) {
    const d = duration();
    ui.seek.max = d ? d.toFixed(3) : "1";
    if (!seekDragging) ui.seek.value = t.toFixed(3);
    ui.time.textContent = `${fmt(t)} / ${fmt(d)}`;
  }

  let lastFrame = performance.now();
  let lastWatchNote = 0;
  const SLACK_MS = 250;          // the server's allowance for a video stopped a frame before its end
  function watchLeft(now) {
    const v = (current && current.vote) || {};
    let left = 0;
    if (v.min_watch_s) left = Math.max(left, v.min_watch_s - (now - shownAt) / 1000);
    if (v.min_watch_share) {
      for (const side of ["left", "right"]) {
        const d = videos[side].duration;
        const need = isFinite(d) && d > 0 ? v.min_watch_share * d * 1000 - SLACK_MS : Infinity;
        left = Math.max(left, (need - watched[side]) / 1000 / clock.rate);
      }
    }
    return left;
  }
  function tick(now) {
    const dt = now - lastFrame;
    lastFrame = now;
    if (current && clock.playing) {
      // Hold the clock while a video that should be playing is still buffering.
      const t = masterTime(now);
      const starving = ["left", "right"].some((s) => {
        const v = videos[s];
        return t < (v.duration || 0) - 0.05 && v.readyState < 3;
      });
      if (starving && !clock.holding) { rebase(t, now); clock.holding = true; }
      else if (!starving && clock.holding) { rebase(clock.pos0, now); clock.holding = false; }

      const m = masterTime(now);
      for (const side of ["left", "right"]) {
        const v = videos[side];
        const d = v.duration || 0;
        if (m >= d - 0.02 || (v.ended && m >= d - 0.3)) {  // this video is over: rest on its last frame
          if (!v.paused) v.pause();
          continue;
        }
        if (clock.holding) {
          // Wait for the one that is buffering: pause the ready one, keep the starving one playing
          // (a paused element may stop fetching, and the hold would never end).
          if (v.readyState >= 3) { if (!v.paused) v.pause(); }
          else if (v.paused) { const p = v.play(); if (p && p.catch) p.catch(() => {}); }
          continue;
        }
        if (v.ended) setVideoTime(side, m);  // play() on an ended video would restart it from 0
        if (v.paused) { const p = v.play(); if (p && p.catch) p.catch(() => {}); }
        const drift = v.currentTime - m;
        if (Math.abs(drift) > HARD_DRIFT_S) {
          setVideoTime(side, m);
          v.playbackRate = clock.rate;
        } else if (Math.abs(drift) > SOFT_DRIFT_S) {
          const trim = Math.max(-0.2, Math.min(0.2, -drift));  // catch up within about a second
          v.playbackRate = clock.rate * (1 + trim);
        } else if (v.playbackRate !== clock.rate) {
          v.playbackRate = clock.rate;
        }
        watched[side] += dt * clock.rate;
      }
      if (m >= duration() && duration() > 0) pause();
      render(m);
    }
    if (current && !watchOk && now - lastWatchNote > 250) {
      lastWatchNote = now;
      const left = watchLeft(now);
      if (left <= 0) { watchOk = true; status(""); updateButtons(); }
      else status(`Watch a little longer: ${left.toFixed(1)} s before you can choose.`);
    }
    requestAnimationFrame(tick);
  }

  // A seek that did not come from us (devtools, a test, the browser's own UI) moves the clock.
  for (const side of ["left", "right"]) {
    videos[side].addEventListener("seeking", () => {
      const v = videos[side];
      if (Math.abs(v.currentTime - lastSet[side]) > 0.05) {
        const other = side === "left" ? "right" : "left";
        const now = performance.now();
        rebase(v.currentTime, now);
        lastSet[side] = v.currentTime;
        setVideoTime(other, v.currentTime);
        render(v.currentTime);
      }
    });
    videos[side].addEventListener("loadedmetadata", () => render(masterTime(performance.now())));
    videos[side].addEventListener("error", () => status("A video failed to load. Reload the page to try again.", true));
  }

  ui.seek.addEventListener("pointerdown", () => { seekDragging = true; });
  ui.seek.addEventListener("pointerup", () => { seekDragging = false; });
  ui.seek.addEventListener("input", () => seekAll(Number(ui.seek.value)));
  ui.play.addEventListener("click", togglePlay);
  document.querySelectorAll(".speed").forEach((b) => b.addEventListener("click", () => setRate(Number(b.dataset.rate))));

  // ------------------------------------------------------------------ the pair
  function status(msg, isError) {
    ui.status.textContent = msg || "";
    ui.status.classList.toggle("error", !!isError);
  }

  // Level 0 is where every episode starts, not something to do: it reads as the floor, "none of the below"
  function rung(i, text) { return i === 0 ? "none of the below" : text; }

  function buildLevels(side, rubric) {
    const box = ui.levels[side];
    box.innerHTML = "";
    rubric.forEach((text, i) => {
      const b = document.createElement("button");
      b.type = "button";
      b.textContent = String(i);
      b.title = `${i}: ${rung(i, text)}` + (i < 9 ? ` (${side === "left" ? "" : "Shift+"}${i + 1})` : "");
      b.setAttribute("role", "radio");
      b.setAttribute("aria-checked", "false");
      b.addEventListener("click", () => chooseLevel(side, i));
      box.appendChild(b);
    });
  }

  function chooseLevel(side, i) {
    if (!current || !current.study.ask_levels || i >= current.task.rubric.length) return;
    levels[side] = i;
    ui.levels[side].querySelectorAll("button").forEach((b, j) => {
      b.classList.toggle("chosen", j === i);
      b.setAttribute("aria-checked", j === i ? "true" : "false");
    });
    updateButtons();
  }

  function levelsReady() {
    return !current.study.ask_levels || (levels.left !== null && levels.right !== null);
  }
  function extrasReady() {
    const v = current.vote || {};
    const crit = (v.criteria || []).every((q) => answers[q]);
    return crit && (!v.reason || ui.reason.value.trim().length > 0);
  }

  function buildExtras(pair) {
    const v = pair.vote || {};
    answers = {};
    ui.criteria.innerHTML = "";
    (v.criteria || []).forEach((q) => {
      const row = document.createElement("div");
      row.className = "criterion";
      row.setAttribute("role", "radiogroup");
      row.setAttribute("aria-label", q);
      const label = document.createElement("span");
      label.className = "criterion-q";
      label.textContent = q;
      row.appendChild(label);
      for (const a of ["left", "same", "right"]) {
        const b = document.createElement("button");
        b.type = "button";
        b.textContent = a === "same" ? "Same" : a === "left" ? "Left" : "Right";
        b.dataset.answer = a;
        b.setAttribute("role", "radio");
        b.setAttribute("aria-checked", "false");
        b.addEventListener("click", () => {
          answers[q] = a;
          row.querySelectorAll("button").forEach((x) => {
            x.classList.toggle("chosen", x === b);
            x.setAttribute("aria-checked", x === b ? "true" : "false");
          });
          updateButtons();
        });
        row.appendChild(b);
      }
      ui.criteria.appendChild(row);
    });
    ui.reason.value = "";
    ui.reasonBox.hidden = !v.reason;
    ui.extra.hidden = !(v.reason || (v.criteria || []).length);
    ui.buttons.both_bad.hidden = !v.both_bad;
  }
  ui.reason.addEventListener("input", () => updateButtons());

  function updateButtons() {
    const ok = !!current && !busy && levelsReady() && extrasReady() && watchOk;
    for (const k of ["left", "right", "tie", "both_bad"]) ui.buttons[k].disabled = !ok;
    if (current && current.study.ask_levels && !levelsReady()) status("Mark the level each video reached, then choose.");
  }

  function show(pair) {
    current = pair;
    levels = { left: null, right: null };
    watched = { left: 0, right: 0 };
    shownAt = performance.now();
    watchOk = !(pair.vote && (pair.vote.min_watch_s || pair.vote.min_watch_share));
    buildExtras(pair);
    pause();
    rebase(0, performance.now());
    ui.title.textContent = pair.task.title;
    ui.description.textContent = pair.task.description;
    ui.rubric.innerHTML = "";
    pair.task.rubric.forEach((step, i) => {
      const li = document.createElement("li");
      li.textContent = rung(i, step);
      if (i === 0) li.className = "floor";
      ui.rubric.appendChild(li);
    });
    const ties = !!pair.study.allow_ties, ask = !!pair.study.ask_levels;
    ui.buttons.tie.hidden = !ties;
    document.querySelector(".tie-help").hidden = !ties;
    document.querySelector(".level-help").hidden = !ask;
    for (const side of ["left", "right"]) {
      ui.levels[side].hidden = !ask;
      if (ask) buildLevels(side, pair.task.rubric);
      lastSet[side] = 0;
      videos[side].src = pair[side].url;
      videos[side].load();
    }
    render(0);
    status("");
    updateButtons();
    // Start once both can play (muted autoplay is allowed everywhere).
    let ready = 0;
    const onReady = () => { if (++ready === 2 && current === pair) play(); };
    for (const side of ["left", "right"]) videos[side].addEventListener("canplay", onReady, { once: true });
  }

  function completed(c) {
    finished("You have finished this study. Thank you!");
    $("completion").hidden = !c.code && !c.url;
    $("completion-code").textContent = c.code || "";
    $("completion-code").hidden = !c.code;
    const link = $("completion-link");
    if (c.url) {
      link.href = c.url;
      link.hidden = false;
      setTimeout(() => window.location.assign(c.url), 3000);  // the platform records the completion there
    }
  }

  function finished(message, nextUrl) {
    current = null;
    pause();
    for (const side of ["left", "right"]) { videos[side].removeAttribute("src"); videos[side].load(); }
    root.classList.add("finished");
    ui.emptyMessage.textContent = message || "There are no more pairs for you to judge right now. Thank you!";
    const next = $("next-study");
    next.hidden = !nextUrl;
    if (nextUrl) next.href = nextUrl;
    ui.empty.hidden = false;
    updateButtons();
  }

  async function api(url, options) {
    const headers = Object.assign({ "Accept": "application/json" }, (options && options.headers) || {});
    const res = await fetch(url, Object.assign({ credentials: "same-origin" }, options || {}, { headers }));
    let body = null;
    try { body = await res.json(); } catch (e) { body = { message: `HTTP ${res.status}` }; }
    return { res, body };
  }

  async function loadNext() {
    busy = true;
    updateButtons();
    try {
      const { res, body } = await api(NEXT_URL);
      if (!res.ok) { status(body.message || `Could not load a pair (HTTP ${res.status}).`, true); return; }
      if (typeof body.done === "number") ui.done.textContent = String(body.done);
      if (body.completion) { completed(body.completion); return; }
      if (body.assignment === null) { finished(body.message, body.next_url); return; }
      root.classList.remove("finished");
      ui.empty.hidden = true;
      busy = false;
      show(body);
    } catch (e) {
      status("The server could not be reached. Check your connection and reload.", true);
    } finally {
      busy = false;
      updateButtons();
    }
  }

  async function judge(outcome) {
    if (!current || busy) return;
    if (outcome === "tie" && !current.study.allow_ties) return;
    if (outcome === "both_bad" && !(current.vote && current.vote.both_bad)) return;
    if (!watchOk || !extrasReady()) { updateButtons(); return; }
    if (!levelsReady()) { status("Mark the level each video reached first.", true); return; }
    busy = true;
    updateButtons();
    ui.buttons[outcome].classList.add("sent");
    const payload = {
      assignment: current.assignment, outcome,
      watched_ms: { left: Math.round(watched.left), right: Math.round(watched.right) },
    };
    if (current.study.ask_levels) payload.levels = { left: levels.left, right: levels.right };
    const v = current.vote || {};
    if ((v.criteria || []).length) payload.criteria = Object.assign({}, answers);
    if (v.reason) payload.reason = ui.reason.value.trim();
    try {
      const { res, body } = await api(POST_URL, {
        method: "POST", body: JSON.stringify(payload),
        headers: { "Content-Type": "application/json", "X-CSRFToken": CSRF },
      });
      if (res.status === 201 || res.status === 200) {
        ui.done.textContent = String(body.done);
        offerUndo(current);
        busy = false;
        await loadNext();
      } else if (res.status === 410) {
        status(body.message || "This pair expired; loading a new one.", true);
        busy = false;
        await loadNext();
      } else {
        status(body.message || `The judgment was not accepted (HTTP ${res.status}).`, true);
      }
    } catch (e) {
      status("The server could not be reached; your choice was not saved. Try again.", true);
    } finally {
      ui.buttons[outcome].classList.remove("sent");
      busy = false;
      updateButtons();
    }
  }

  for (const k of ["left", "right", "tie", "both_bad"]) ui.buttons[k].addEventListener("click", () => judge(k));

  // ------------------------------------------------------------------ undo: the last vote, for UNDO_MS
  const UNDO_MS = 10000;
  const undoButton = $("undo");
  let undoable = null, undoTimer = null;

  function offerUndo(pair) {
    undoable = pair;
    undoButton.hidden = false;
    clearTimeout(undoTimer);
    undoTimer = setTimeout(() => { undoable = null; undoButton.hidden = true; }, UNDO_MS);
  }

  async function undo() {
    if (!undoable || busy) return;
    const pair = undoable;
    undoable = null;
    undoButton.hidden = true;
    clearTimeout(undoTimer);
    busy = true;
    try {
      const { res, body } = await api(`${POST_URL}/${pair.assignment}/undo`, {
        method: "POST", headers: { "X-CSRFToken": CSRF },
      });
      if (!res.ok) { status(body.message || `The vote could not be undone (HTTP ${res.status}).`, true); return; }
      ui.done.textContent = String(body.done);
      root.classList.remove("finished");
      ui.empty.hidden = true;
      busy = false;
      show(pair);  // the same pair again: the next vote on it replaces the one taken back
      status("Vote taken back: judge this pair again.");
    } catch (e) {
      status("The server could not be reached; the vote stands.", true);
    } finally {
      busy = false;
      updateButtons();
    }
  }
  undoButton.addEventListener("click", undo);

  // ------------------------------------------------------------------ keyboard
  document.addEventListener("keydown", (e) => {
    if (e.ctrlKey || e.metaKey || e.altKey) return;
    const tag = (e.target && e.target.tagName) || "";
    if (tag === "INPUT" && e.target.type === "text") return;
    // the seek bar has focus after a click on it: its arrow keys move it (the browser's own), they never vote
    if (tag === "INPUT" && e.target.type === "range" && e.key.startsWith("Arrow")) return;
    let handled = true;
    if (e.code === "Space") togglePlay();
    else if (e.key === "ArrowLeft") judge("left");
    else if (e.key === "ArrowRight") judge("right");
    else if (e.key === "ArrowDown") judge("tie");
    else if (e.key === ",") seekAll(masterTime(performance.now()) - 1);
    else if (e.key === ".") seekAll(masterTime(performance.now()) + 1);
    else if (e.key === "u" || e.key === "U") undo();
    else if (e.key === "x" || e.key === "X") setRate(RATES[(RATES.indexOf(clock.rate) + 1) % RATES.length]);
    else if (/^Digit[1-9]$/.test(e.code)) chooseLevel(e.shiftKey ? "right" : "left", Number(e.code.slice(5)) - 1);
    else handled = false;
    if (handled) e.preventDefault();
  });

  // For tests and curious admins: the sync state, read-only.
  window.judgeState = () => ({
    assignment: current && current.assignment, playing: clock.playing, holding: clock.holding, rate: clock.rate,
    master: masterTime(performance.now()), left: videos.left.currentTime, right: videos.right.currentTime,
  });

  requestAnimationFrame(tick);
  loadNext();
})();
