// evorob labeller: draw, per image column, the lowest row that is not ground.
// No build step and nothing from the network: this file is the whole client.
//
// Model: each image has `rows`, one entry per column: null (unlabelled), -1
// (ground to the top) or a row 0..H-1 (0 = top). Tools edit single cells
// (paint, ground to top, erase, a polyline interpolated column by column), and
// every finished edit is a list of cells [column, before, after]. The tab never
// rebuilds a row from an old copy: an edit, an undo, a redo, a moved polyline
// point or an imported mask touches only the columns it changes.
//
// Saving sends those columns as a patch, each with the value the edit started
// from; the server writes a column only if it still holds that value, so no tab
// overwrites columns it did not touch. A column another tab changed from the
// same value is answered as a conflict: it shows the other tab's value, marked,
// until the user keeps their own or takes the other one.
"use strict";
(() => {
  const $ = (id) => document.getElementById(id);
  const ZOOMS = [1, 2, 3, 4, 6, 8, 12, 16];
  const POINT_RADIUS = 6; // screen pixels
  const RETRY_MS = 3000;
  const canvas = $("canvas");
  const ctx = canvas.getContext("2d");

  const S = {
    width: 0, images: [], index: -1, name: null, img: null,
    mode: "polyline", zoom: 1, zoomChosen: false,
    complete: 0, total: 0, maxMask: 0,
    entries: new Map(), drag: null, hover: null, showToken: 0,
    savedOnce: false, notice: null,
  };

  // ---- server -------------------------------------------------------------
  async function api(method, url, body, type) {
    const options = { method, headers: {} };
    if (body !== undefined) { options.body = body; options.headers["Content-Type"] = type; }
    let response;
    try {
      response = await fetch(url, options);
    } catch (err) {
      const e = new Error("server unreachable"); e.retry = true; throw e;
    }
    if (!response.ok) {
      let message = `${response.status} ${response.statusText}`;
      try { const j = await response.json(); if (j.detail) message = String(j.detail); } catch (_) { /* not JSON */ }
      const e = new Error(message); e.retry = response.status >= 500; throw e;
    }
    return response.json();
  }
  const q = (name) => "?name=" + encodeURIComponent(name);
  const labelledCount = (rows) => rows.reduce((n, r) => n + (r === null ? 0 : 1), 0);

  function noteRows(name, rows) {
    const item = S.images.find((i) => i.name === name);
    if (item) item.labelled = labelledCount(rows);
  }

  function newEntry(name, rows) {
    return {
      name,
      rows: rows.slice(), // what the tab shows: the server's rows and this tab's edits
      points: [], line: new Map(), lineBase: new Map(), lastPoint: null,
      undo: [], redo: [], txn: null,
      patch: new Map(), // column -> {from, to}: edited, not sent yet
      sent: null, // the patch in flight
      conflicts: new Map(), // column -> {mine, disk}: refused, waiting for the user
      inflight: false, error: null,
    };
  }

  // Take the server's rows, except where this tab has edits not yet on disk.
  function merge(e, rows) {
    for (let c = 0; c < S.width; c++) {
      if (e.patch.has(c) || (e.sent && e.sent.has(c)) || (e.txn && e.txn.cells.has(c))) continue;
      e.rows[c] = rows[c];
    }
  }

  async function save(name) {
    const e = S.entries.get(name);
    if (e.inflight || !e.patch.size) return; // a running save sends newer edits when it is done
    e.inflight = true; S.notice = null; updateStatus();
    try {
      while (e.patch.size) {
        const sent = e.patch;
        e.patch = new Map(); e.sent = sent;
        const changes = [...sent].map(([column, p]) => ({ column, from: p.from, to: p.to }));
        let res;
        try {
          res = await api("PATCH", "/api/labels" + q(name), JSON.stringify({ changes }), "application/json");
        } catch (err) {
          // Put the columns back under any newer edit of them, which started from `to`.
          for (const [c, p] of sent) {
            const newer = e.patch.get(c);
            if (newer) newer.from = p.from; else e.patch.set(c, p);
          }
          throw err;
        } finally {
          e.sent = null;
        }
        for (const k of res.conflicts) {
          if (!e.patch.has(k.column)) e.conflicts.set(k.column, { mine: k.to, disk: k.disk });
        }
        merge(e, res.rows);
        e.error = null; S.savedOnce = true;
        noteRows(name, e.rows); setProgress(res.complete, res.total);
      }
    } catch (err) {
      e.error = err.message;
      if (err.retry) setTimeout(() => { if (e.error) save(name); }, RETRY_MS);
    } finally {
      e.inflight = false; updateStatus();
      if (name === S.name) { render(); updateInfo(); }
    }
  }

  function pending() {
    let n = 0;
    for (const e of S.entries.values()) {
      if (e.inflight || e.patch.size || e.error || e.conflicts.size) n++;
    }
    return n;
  }

  // ---- edits ----------------------------------------------------------------
  const entry = () => (S.name === null ? null : S.entries.get(S.name));
  const copyPoints = (points) => points.map((p) => ({ ...p }));
  const lineState = (e) => ({ points: copyPoints(e.points), line: new Map(e.line), lineBase: new Map(e.lineBase) });

  // An edit: begin, change cells with setCell, commit (one undo step, one save).
  function begin(e) { e.txn = { cells: new Map(), before: lineState(e) }; }
  function setCell(e, c, value) {
    if (!e.txn.cells.has(c)) e.txn.cells.set(c, e.rows[c]);
    e.rows[c] = value;
  }
  // Queue [column, from, to] cells for the server; a newer edit of a queued
  // column keeps the older `from`, the value on disk when this tab first changed it.
  function record(e, cells) {
    for (const [c, from, to] of cells) {
      e.conflicts.delete(c); // edited again: the user has decided
      const p = e.patch.get(c);
      if (p) p.to = to; else e.patch.set(c, { from, to });
    }
  }
  function commit(e) {
    const t = e.txn; e.txn = null;
    if (!t) return;
    const cells = [];
    for (const [c, before] of t.cells) if (before !== e.rows[c]) cells.push([c, before, e.rows[c]]);
    const after = lineState(e);
    const moved = JSON.stringify(t.before.points) !== JSON.stringify(after.points);
    if (!cells.length && !moved) { render(); return; }
    e.undo.push({ cells, before: t.before, after });
    if (e.undo.length > 500) e.undo.shift();
    e.redo = [];
    record(e, cells);
    changed(e);
  }
  function changed(e) {
    noteRows(e.name, e.rows);
    if (e === entry()) { render(); updateInfo(); }
    save(e.name);
  }

  // Undo and redo are patches of the step's own columns. A column that no
  // longer shows the step's value was changed by another tab since: left alone.
  function replay(e, step, forward) {
    const cells = [];
    for (const [c, before, after] of step.cells) {
      const [from, to] = forward ? [before, after] : [after, before];
      if (e.rows[c] !== from) continue;
      e.rows[c] = to;
      cells.push([c, from, to]);
    }
    const state = forward ? step.after : step.before;
    e.points = copyPoints(state.points); e.line = new Map(state.line);
    e.lineBase = new Map(state.lineBase); e.lastPoint = null;
    record(e, cells);
    changed(e);
  }
  function undo() {
    const e = entry(); if (!e || e.txn || !e.undo.length) return;
    const step = e.undo.pop(); e.redo.push(step); replay(e, step, false);
  }
  function redo() {
    const e = entry(); if (!e || e.txn || !e.redo.length) return;
    const step = e.redo.pop(); e.undo.push(step); replay(e, step, true);
  }

  function sortPoints(e) { e.points.sort((a, b) => a.x - b.x); }
  // The polyline's rows: per column between consecutive points, rounded.
  function interpolate(pts) {
    const values = new Map();
    if (pts.length === 1) values.set(pts[0].x, pts[0].y);
    for (let i = 0; i + 1 < pts.length; i++) {
      const a = pts[i], b = pts[i + 1];
      for (let c = a.x; c <= b.x; c++) {
        const t = b.x === a.x ? 1 : (c - a.x) / (b.x - a.x);
        values.set(c, Math.round(a.y + t * (b.y - a.y)));
      }
    }
    return values;
  }
  // Re-draw the line after its points changed: only columns whose line value
  // changes are touched. A column the line no longer covers gets back what it
  // had before the line reached it, unless it no longer shows the line's value.
  function applyLine(e) {
    const next = interpolate(e.points), prev = e.line;
    for (const [c, v] of prev) {
      if (next.has(c)) continue;
      if (e.rows[c] === v) setCell(e, c, e.lineBase.get(c));
      e.lineBase.delete(c);
    }
    for (const [c, v] of next) {
      if (prev.get(c) === v) continue;
      if (!prev.has(c)) e.lineBase.set(c, e.rows[c]);
      setCell(e, c, v);
    }
    e.line = next;
  }
  function commitLine(e) {
    if (e) { e.points = []; e.line = new Map(); e.lineBase = new Map(); e.lastPoint = null; }
  }
  function removePoint(e, point) {
    e.points.splice(e.points.indexOf(point), 1);
    applyLine(e);
    e.lastPoint = null;
  }
  function deleteLastPoint() {
    const e = entry(); if (!e || e.txn || !e.points.length) return;
    begin(e); removePoint(e, e.lastPoint || e.points[e.points.length - 1]); commit(e);
  }
  function newLine() { commitLine(entry()); render(); updateInfo(); }

  function paintSpan(e, a, b) {
    const lo = Math.min(a.x, b.x), hi = Math.max(a.x, b.x);
    for (let c = lo; c <= hi; c++) {
      if (S.mode === "top") setCell(e, c, -1);
      else if (S.mode === "erase") setCell(e, c, null);
      else {
        const t = a.x === b.x ? 1 : (c - a.x) / (b.x - a.x);
        setCell(e, c, Math.round(a.y + t * (b.y - a.y)));
      }
    }
  }

  // The user's answer to a conflict: their own values again, or the other tab's.
  function keepMine() {
    const e = entry(); if (!e || e.txn || !e.conflicts.size) return;
    const cells = [];
    for (const [c, k] of e.conflicts) { cells.push([c, e.rows[c], k.mine]); e.rows[c] = k.mine; }
    e.conflicts.clear();
    record(e, cells);
    changed(e);
  }
  function takeTheirs() {
    const e = entry(); if (!e || !e.conflicts.size) return;
    e.conflicts.clear(); // the rows already show the other tab's values
    render(); updateInfo(); updateStatus();
  }

  // ---- pointer --------------------------------------------------------------
  function toImage(ev) {
    const r = canvas.getBoundingClientRect();
    const clamp = (v, n) => Math.max(0, Math.min(n - 1, v));
    return {
      x: clamp(Math.floor((ev.clientX - r.left) / S.zoom), S.img.naturalWidth),
      y: clamp(Math.floor((ev.clientY - r.top) / S.zoom), S.img.naturalHeight),
    };
  }
  function hitPoint(e, ev) {
    const r = canvas.getBoundingClientRect();
    const sx = ev.clientX - r.left, sy = ev.clientY - r.top;
    let best = null, bestD = POINT_RADIUS + 2;
    for (const p of e.points) {
      const d = Math.hypot((p.x + 0.5) * S.zoom - sx, (p.y + 0.5) * S.zoom - sy);
      if (d <= bestD) { best = p; bestD = d; }
    }
    return best;
  }

  canvas.addEventListener("contextmenu", (ev) => ev.preventDefault());
  canvas.addEventListener("pointerdown", (ev) => {
    const e = entry(); if (!e || !S.img || e.txn) return;
    canvas.focus();
    const p = toImage(ev);
    if (S.mode === "polyline") {
      const hit = hitPoint(e, ev);
      if (ev.button === 2 || ev.shiftKey) {
        if (hit) { begin(e); removePoint(e, hit); commit(e); }
        return;
      }
      if (ev.button !== 0) return;
      begin(e);
      let point = hit;
      if (!point) { point = { x: p.x, y: p.y }; e.points.push(point); sortPoints(e); applyLine(e); }
      e.lastPoint = point;
      S.drag = { kind: "point", point };
    } else {
      if (ev.button !== 0) return;
      commitLine(e); begin(e);
      paintSpan(e, p, p);
      S.drag = { kind: "paint", last: p };
    }
    canvas.setPointerCapture(ev.pointerId);
    render();
  });
  canvas.addEventListener("pointermove", (ev) => {
    if (!S.img) return;
    const p = toImage(ev);
    S.hover = p;
    $("cursor").textContent = `column ${p.x}, row ${p.y}`;
    const e = entry();
    if (S.drag && e && e.txn) {
      if (S.drag.kind === "point") {
        if (S.drag.point.x !== p.x || S.drag.point.y !== p.y) {
          S.drag.point.x = p.x; S.drag.point.y = p.y;
          sortPoints(e); applyLine(e);
        }
      } else {
        paintSpan(e, S.drag.last, p); S.drag.last = p;
      }
    }
    render();
  });
  function endDrag() {
    const e = entry(); const drag = S.drag; S.drag = null;
    if (drag && e) commit(e);
  }
  canvas.addEventListener("pointerup", endDrag);
  canvas.addEventListener("pointercancel", endDrag);
  canvas.addEventListener("pointerleave", () => { S.hover = null; render(); });
  $("viewport").addEventListener("wheel", (ev) => {
    if (!ev.ctrlKey) return;
    ev.preventDefault();
    zoomBy(ev.deltaY < 0 ? 1 : -1, { x: ev.clientX, y: ev.clientY });
  }, { passive: false });

  // ---- drawing --------------------------------------------------------------
  function render() {
    const e = entry(), img = S.img;
    if (!e || !img) return;
    const W = img.naturalWidth, H = img.naturalHeight, z = S.zoom, rows = e.rows;
    if (canvas.width !== W * z) canvas.width = W * z;
    if (canvas.height !== H * z) canvas.height = H * z;
    ctx.imageSmoothingEnabled = false;
    ctx.drawImage(img, 0, 0, W * z, H * z);
    ctx.fillStyle = "rgba(0, 220, 90, 0.22)"; // ground below the boundary
    for (let c = 0; c < S.width; c++) {
      const r = rows[c];
      if (r !== null && r < H - 1) ctx.fillRect(c * z, (r + 1) * z, z, (H - 1 - r) * z);
    }
    ctx.strokeStyle = "#f5c400"; ctx.lineWidth = Math.max(1.5, z / 2);
    ctx.beginPath();
    let open = false;
    for (let c = 0; c < S.width; c++) {
      const r = rows[c];
      if (r === null || r < 0) { open = false; continue; }
      const y = (r + 0.5) * z;
      if (open) ctx.lineTo(c * z, y); else { ctx.moveTo(c * z, y); open = true; }
      ctx.lineTo((c + 1) * z, y);
    }
    ctx.stroke();
    const bar = Math.max(3, z);
    ctx.fillStyle = "#ff4fd8"; // ground to the top
    for (let c = 0; c < S.width; c++) if (rows[c] === -1) ctx.fillRect(c * z, 0, z, bar);
    ctx.fillStyle = "rgba(255, 70, 70, 0.85)"; // not labelled yet
    for (let c = 0; c < S.width; c++) if (rows[c] === null) ctx.fillRect(c * z, H * z - bar, z, bar);
    ctx.fillStyle = "rgba(255, 140, 0, 0.35)"; // conflicts: the whole column, until decided
    for (const c of e.conflicts.keys()) ctx.fillRect(c * z, 0, z, H * z);
    if (e.points.length) {
      ctx.strokeStyle = "#29d3ff"; ctx.lineWidth = 1.5; ctx.beginPath();
      e.points.forEach((p, i) => {
        const x = (p.x + 0.5) * z, y = (p.y + 0.5) * z;
        if (i) ctx.lineTo(x, y); else ctx.moveTo(x, y);
      });
      ctx.stroke();
      for (const p of e.points) {
        ctx.beginPath(); ctx.arc((p.x + 0.5) * z, (p.y + 0.5) * z, POINT_RADIUS - 1, 0, 2 * Math.PI);
        ctx.fillStyle = p === e.lastPoint ? "#29d3ff" : "#ffffff"; ctx.fill(); ctx.stroke();
      }
    }
    if (S.hover && !S.drag) {
      ctx.strokeStyle = "rgba(255, 255, 255, 0.35)"; ctx.lineWidth = 1; ctx.beginPath();
      ctx.moveTo((S.hover.x + 0.5) * z, 0); ctx.lineTo((S.hover.x + 0.5) * z, H * z); ctx.stroke();
    }
  }

  // "c3-c7, c12": conflicting columns as ranges.
  function spans(columns) {
    const out = [];
    for (const c of columns) {
      const last = out[out.length - 1];
      if (last && last[1] === c - 1) last[1] = c; else out.push([c, c]);
    }
    return out.map(([a, b]) => (a === b ? `c${a}` : `c${a}\u2013c${b}`)).join(", ");
  }
  function setProgress(complete, total) { S.complete = complete; S.total = total; updateInfo(); }
  function updateStatus() {
    const el = $("status");
    let saving = 0, error = null, conflict = null;
    for (const [name, e] of S.entries) {
      if (e.inflight) saving++;
      if (e.error) error = e.error;
      if (e.conflicts.size && (conflict === null || name === S.name)) conflict = name;
    }
    if (error) { el.dataset.state = "error"; el.textContent = "Not saved: " + error; }
    else if (conflict !== null) { el.dataset.state = "conflict"; el.textContent = `Conflict in ${conflict}`; }
    else if (S.notice) { el.dataset.state = S.notice.state; el.textContent = S.notice.text; }
    else if (saving) { el.dataset.state = "saving"; el.textContent = "Saving\u2026"; }
    else if (S.savedOnce) { el.dataset.state = "saved"; el.textContent = "Saved"; }
    else { el.dataset.state = "idle"; el.textContent = ""; }
    const e = entry(), box = $("conflict");
    if (!e || !e.conflicts.size) { box.hidden = true; return; }
    const columns = [...e.conflicts.keys()].sort((a, b) => a - b);
    const n = columns.length;
    $("conflict-text").textContent = `Conflict: another tab changed ${n} column${n === 1 ? "" : "s"} ` +
      `you changed too (${spans(columns)}). Shown: the other tab's labels, saved.`;
    box.hidden = false;
  }
  function notify(text, state) { S.notice = { text, state }; updateStatus(); }
  function updateInfo() {
    const e = entry(), n = S.images.length;
    $("position").textContent = n ? `${S.index + 1} / ${n}` : "\u2013 / \u2013";
    $("image-name").textContent = S.name || "";
    $("progress").textContent = `${S.complete} of ${S.total} labelled`;
    $("progress-bar").max = Math.max(1, S.total); $("progress-bar").value = S.complete;
    $("columns").textContent = e ? `${labelledCount(e.rows)} / ${S.width} columns` : "";
    $("zoom-level").textContent = `${S.zoom}\u00d7`;
    $("prev").disabled = S.index <= 0; $("next").disabled = S.index >= n - 1;
    $("undo").disabled = !e || !e.undo.length; $("redo").disabled = !e || !e.redo.length;
    $("new-line").disabled = !e || !e.points.length;
    for (const b of document.querySelectorAll("#tools button")) {
      b.setAttribute("aria-checked", String(b.dataset.mode === S.mode)); b.setAttribute("role", "radio");
    }
    updateStatus();
  }

  // ---- navigation, zoom, tools -----------------------------------------------
  function fitZoom(img) {
    const vp = $("viewport");
    const fit = Math.min((vp.clientWidth - 24) / img.naturalWidth, (vp.clientHeight - 24) / img.naturalHeight);
    let z = ZOOMS[0];
    for (const level of ZOOMS) if (level <= fit) z = level;
    return z;
  }
  function zoomBy(step, anchor) {
    const i = ZOOMS.indexOf(S.zoom), j = Math.max(0, Math.min(ZOOMS.length - 1, i + step));
    if (i === j || !S.img) return;
    const vp = $("viewport"), box = vp.getBoundingClientRect();
    const a = anchor || { x: box.left + vp.clientWidth / 2, y: box.top + vp.clientHeight / 2 };
    const r = canvas.getBoundingClientRect();
    const ix = (a.x - r.left) / S.zoom, iy = (a.y - r.top) / S.zoom;
    S.zoom = ZOOMS[j]; S.zoomChosen = true;
    render(); updateInfo();
    const r2 = canvas.getBoundingClientRect(); // keep the pixel under the anchor in place
    vp.scrollLeft += r2.left + ix * S.zoom - a.x; vp.scrollTop += r2.top + iy * S.zoom - a.y;
  }
  function setMode(mode) { if (mode !== "polyline") newLine(); S.mode = mode; updateInfo(); }

  async function show(index) {
    if (!S.images.length) return;
    index = Math.max(0, Math.min(S.images.length - 1, index));
    if (index === S.index && S.img) return;
    const current = entry();
    if (current && current.txn) return; // in the middle of a drag
    const name = S.images[index].name;
    commitLine(current);
    const token = ++S.showToken;
    const img = new Image();
    img.src = "/api/image" + q(name);
    let data;
    try {
      [, data] = await Promise.all([img.decode(), api("GET", "/api/labels" + q(name))]);
    } catch (err) {
      if (token === S.showToken) notify(`Cannot open ${name}: ${err.message}`, "error");
      return;
    }
    if (token !== S.showToken) return; // a later navigation won
    let e = S.entries.get(name);
    if (!e) { e = newEntry(name, data.rows); S.entries.set(name, e); } else merge(e, data.rows); // other tabs' work
    noteRows(name, e.rows); setProgress(data.complete, data.total);
    S.index = index; S.name = name; S.img = img;
    history.replaceState(null, "", "#" + encodeURIComponent(name));
    if (!S.zoomChosen) S.zoom = fitZoom(img);
    S.notice = null; updateStatus(); render(); updateInfo();
  }
  function nextTodo() {
    const n = S.images.length;
    for (let k = 1; k <= n; k++) {
      const i = (S.index + k) % n;
      if (S.images[i].labelled < S.width) { show(i); return; }
    }
    notify("Every image is fully labelled", "saved");
  }

  // The server derives the rows; the page applies them as one edit of its own
  // (a patch like any other, so it can be undone and cannot wipe other tabs' work).
  async function importMask(file) {
    const e = entry();
    if (!file || !e) return;
    const name = e.name;
    if (file.size > S.maxMask) { notify(`Mask larger than ${S.maxMask} bytes`, "error"); return; }
    let res;
    try {
      res = await api("POST", "/api/mask" + q(name) + "&save=false", file, "image/png");
    } catch (err) {
      notify("Mask not imported: " + err.message, "error");
      return;
    }
    if (e.txn) { notify("Mask not imported: finish the drag first", "error"); return; }
    commitLine(e); begin(e);
    for (let c = 0; c < S.width; c++) setCell(e, c, res.rows[c]);
    commit(e);
    notify("Mask imported", "saved");
  }

  $("prev").addEventListener("click", () => show(S.index - 1));
  $("next").addEventListener("click", () => show(S.index + 1));
  $("next-todo").addEventListener("click", nextTodo);
  $("undo").addEventListener("click", undo);
  $("redo").addEventListener("click", redo);
  $("new-line").addEventListener("click", newLine);
  $("keep-mine").addEventListener("click", keepMine);
  $("take-theirs").addEventListener("click", takeTheirs);
  $("zoom-in").addEventListener("click", () => zoomBy(1));
  $("zoom-out").addEventListener("click", () => zoomBy(-1));
  for (const b of document.querySelectorAll("#tools button")) b.addEventListener("click", () => setMode(b.dataset.mode));
  $("mask-file").addEventListener("change", (ev) => {
    const file = ev.target.files[0]; ev.target.value = ""; importMask(file);
  });

  const TOOL_KEYS = { l: "polyline", b: "paint", t: "top", e: "erase" };
  document.addEventListener("keydown", (ev) => {
    if (ev.target instanceof HTMLInputElement || ev.altKey) return;
    const k = ev.key, ctrl = ev.ctrlKey || ev.metaKey;
    let handled = true;
    if (ctrl && (k === "z" || k === "Z")) { if (ev.shiftKey) redo(); else undo(); }
    else if (ctrl && k === "y") redo();
    else if (ctrl) handled = false;
    else if (k === "ArrowRight" && ev.shiftKey) nextTodo();
    else if (k === "ArrowRight" || k === "n") show(S.index + 1);
    else if (k === "ArrowLeft" || k === "p") show(S.index - 1);
    else if (k === "z") undo();
    else if (k === "y") redo();
    else if (k === "+" || k === "=") zoomBy(1);
    else if (k === "-" || k === "_") zoomBy(-1);
    else if (k in TOOL_KEYS) setMode(TOOL_KEYS[k]);
    else if (k === "Enter" || k === "Escape") newLine();
    else if (k === "Backspace" || k === "Delete") deleteLastPoint();
    else handled = false;
    if (handled) ev.preventDefault();
  });
  // The image named in the URL: any hash, even a malformed one like "#%", is
  // only a hint, never an error.
  function hashName() {
    const raw = location.hash.slice(1);
    try { return decodeURIComponent(raw); } catch (_) { return raw; }
  }
  window.addEventListener("hashchange", () => {
    const name = hashName();
    const i = S.images.findIndex((item) => item.name === name);
    if (i >= 0) show(i);
  });
  window.addEventListener("beforeunload", (ev) => {
    if (pending()) { ev.preventDefault(); ev.returnValue = ""; }
  });

  // Read-only hooks for tests and the curious.
  window.labeller = {
    state: () => {
      const e = entry();
      return { name: S.name, index: S.index, mode: S.mode, zoom: S.zoom, width: S.width,
        rows: e ? e.rows.slice() : null, points: e ? e.points.map((p) => ({ ...p })) : [],
        conflicts: e ? [...e.conflicts.keys()].sort((a, b) => a - b) : [],
        complete: S.complete, total: S.total };
    },
    pending,
    // Saves still to be answered (conflicts waiting for the user not counted).
    saving: () => [...S.entries.values()].filter((e) => e.inflight || e.patch.size).length,
  };

  async function init() {
    let state;
    try { state = await api("GET", "/api/state"); } catch (err) { notify("Cannot reach the server: " + err.message, "error"); return; }
    S.width = state.width; S.images = state.images; S.maxMask = state.max_mask_bytes;
    setProgress(state.complete, state.total);
    if (state.skipped.length) {
      $("skipped").textContent = `Skipped ${state.skipped.length}: ` +
        state.skipped.map((s) => `${s.name} (${s.reason})`).join(", ");
    }
    const wanted = hashName();
    let start = S.images.findIndex((item) => item.name === wanted);
    if (start < 0) start = Math.max(0, S.images.findIndex((item) => item.labelled < S.width));
    await show(start);
    document.body.dataset.ready = "true";
  }
  init();
})();
