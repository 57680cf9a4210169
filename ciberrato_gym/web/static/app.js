// The CiberRato browser viewer: draws a lab and its robots on a canvas, for a replayed run
// (frames from /api/run, played with a timeline) or a live one (updates pushed over /ws).
// World units are robot diameters with y up (spec §1); the canvas flips y, as the Viewer does.
// The page state is exposed as window.ciberrato (tests read it; nothing else depends on it).
"use strict";

(function () {
  const ROBOT_RADIUS = 0.5;
  const IR_DRAW_MAX = 3.0; // rays longer than this are drawn to here, without a hit dot
  const ROBOT_COLORS = ["#2864c8", "#d9480f", "#2b8a3e", "#862e9c", "#c2255c", "#0b7285"];
  const LED_COLORS = ["#d93025", "#1e8e3e", "#f4b400"]; // End, Returning, Visiting (as logged)
  const MARGIN = 10; // px around the arena
  // labels of start cells, targets and beacons sit this far (units, diagonally) from their
  // centre: outside a robot standing there (radius 0.5), each in its own quadrant
  const LABEL_CLEARANCE = 0.62;

  const V = {
    mode: null, // "replay" or "live"
    scene: null, // {lab, grid, simTime, cycleTime, irAngles?}
    frames: [], // replay: [{t, robots:[...]}]
    index: 0, // replay: the frame shown
    playing: false,
    speed: 1,
    state: { time: 0, robots: [] }, // what is drawn now
    trails: {}, // robot id -> [[x, y], ...]
    status: "",
    error: null,
    ready: false, // the first frame has been drawn
    labels: [], // the text drawn last, with its box in CSS pixels (tests check overlaps)
  };
  window.ciberrato = V;
  V.toPixels = (x, y) => px(x, y); // world units to canvas CSS pixels
  V.robotRadiusPx = () => ROBOT_RADIUS * view.scale;

  const $ = (id) => document.getElementById(id);
  const canvas = $("lab");
  const screen = canvas.getContext("2d");
  let ctx = screen; // what the drawing functions draw on: the screen, or the lab layer
  let labLayer = null; // the static lab, drawn once per scene and size: {image, scene, scale, width, height, labels}
  let view = { scale: 20, width: 0, height: 0 };

  // --- messages ----------------------------------------------------------------------------

  function showError(text, warning) {
    const box = $("error");
    box.textContent = text;
    box.classList.toggle("warning", !!warning);
    box.hidden = !text;
    if (!warning) V.error = text;
  }

  function setStatus(text, kind) {
    V.status = text;
    const el = $("status");
    el.textContent = text;
    el.className = kind || "";
  }

  window.addEventListener("error", (ev) => showError("The viewer page failed: " + ev.message));

  // --- geometry ----------------------------------------------------------------------------

  function px(x, y) {
    return [MARGIN + x * view.scale, MARGIN + (view.height - y) * view.scale];
  }

  function resize() {
    if (!V.scene) return;
    const lab = V.scene.lab;
    const cssWidth = canvas.parentElement.clientWidth - 12;
    view = { scale: (cssWidth - 2 * MARGIN) / lab.width, width: lab.width, height: lab.height };
    const ratio = window.devicePixelRatio || 1;
    const cssHeight = lab.height * view.scale + 2 * MARGIN;
    canvas.style.height = cssHeight + "px";
    canvas.width = Math.round(cssWidth * ratio);
    canvas.height = Math.round(cssHeight * ratio);
    ctx.setTransform(ratio, 0, 0, ratio, 0, 0);
    draw();
  }

  // --- drawing -----------------------------------------------------------------------------

  function polygon(points) {
    ctx.beginPath();
    points.forEach(([x, y], i) => {
      const [u, v] = px(x, y);
      if (i === 0) ctx.moveTo(u, v);
      else ctx.lineTo(u, v);
    });
    ctx.closePath();
  }

  function wallColor(height) {
    // Taller walls darker; a wall of the default height 4 is nearly black.
    const k = Math.max(0, Math.min(1, height / 4));
    const c = Math.round(150 - 100 * k);
    return `rgb(${c}, ${c}, ${c + 12})`;
  }

  function drawLab() {
    const lab = V.scene.lab;
    const s = view.scale;
    const labels = []; // drawn last, over the walls, so a wall next to a target never hides its name
    ctx.fillStyle = "#fbfbf8";
    ctx.fillRect(MARGIN, MARGIN, lab.width * s, lab.height * s);
    ctx.strokeStyle = "#e4e4dc";
    ctx.lineWidth = 1;
    for (let x = 0; x <= lab.width; x += 2) line(px(x, 0), px(x, lab.height));
    for (let y = 0; y <= lab.height; y += 2) line(px(0, y), px(lab.width, y));
    lab.targets.forEach((t, k) => {
      const [u, v] = px(t.x, t.y);
      ctx.beginPath();
      ctx.arc(u, v, t.radius * s, 0, 2 * Math.PI);
      ctx.fillStyle = "rgba(250, 205, 110, 0.55)";
      ctx.fill();
      ctx.strokeStyle = "#d29a2d";
      ctx.stroke();
      // lower right, clear of a robot standing on the target (the home target is a start cell)
      const d = Math.max(t.radius * 0.6, LABEL_CLEARANCE) * s;
      labels.push(["T" + k, u + d, v + d, "#8a5a00", 0.42, "left"]);
    });
    for (const w of lab.walls) {
      polygon(w.corners);
      if (w.height <= 0) {
        ctx.fillStyle = "#12b886"; // a painted line (§7.2): seen only by the line sensor
      } else {
        ctx.fillStyle = wallColor(w.height);
      }
      ctx.fill();
    }
    ctx.strokeStyle = "#32343a";
    ctx.lineWidth = 2;
    ctx.strokeRect(MARGIN, MARGIN, lab.width * s, lab.height * s);
    (V.scene.grid || []).forEach((p, k) => {
      const [u, v] = px(p.x, p.y);
      ctx.beginPath();
      ctx.arc(u, v, ROBOT_RADIUS * s, 0, 2 * Math.PI);
      ctx.setLineDash([3, 3]);
      ctx.strokeStyle = "#9aa0a6";
      ctx.lineWidth = 1;
      ctx.stroke();
      ctx.setLineDash([]);
      // lower left, so the robot that starts here (and its Id above it) leaves it readable
      const d = LABEL_CLEARANCE * s;
      labels.push(["S" + (k + 1), u - d, v + d, "#9aa0a6", 0.34, "right"]);
    });
    lab.beacons.forEach((b, k) => {
      const [u, v] = px(b.x, b.y);
      const r = Math.max(5, 0.28 * s);
      ctx.beginPath();
      ctx.moveTo(u, v - r);
      ctx.lineTo(u + r * 0.87, v + r * 0.5);
      ctx.lineTo(u - r * 0.87, v + r * 0.5);
      ctx.closePath();
      ctx.fillStyle = "#e8590c";
      ctx.fill();
      // upper left: a beacon often stands on a start cell, under the robot and its Id
      const d = LABEL_CLEARANCE * s;
      labels.push([`B${k} h${fmt(b.height)}`, u - d, v - d, "#c2410c", 0.4, "right"]);
    });
    for (const args of labels) label(...args);
  }

  function line(a, b) {
    ctx.beginPath();
    ctx.moveTo(a[0], a[1]);
    ctx.lineTo(b[0], b[1]);
    ctx.stroke();
  }

  function label(text, u, v, color, size, align) {
    ctx.font = `${Math.max(9, Math.round(view.scale * size))}px system-ui, sans-serif`;
    ctx.fillStyle = color;
    ctx.textAlign = align || "center";
    ctx.textBaseline = "middle";
    ctx.strokeStyle = "rgba(251, 251, 248, 0.85)"; // a halo of the floor's colour: readable on a wall or a trail
    ctx.lineWidth = 3;
    ctx.lineJoin = "round";
    ctx.strokeText(text, u, v);
    ctx.fillText(text, u, v);
    const m = ctx.measureText(text);
    const left = align === "left" ? u : align === "right" ? u - m.width : u - m.width / 2;
    const half = (m.actualBoundingBoxAscent + m.actualBoundingBoxDescent) / 2;
    V.labels.push({ text, x0: left, x1: left + m.width, y0: v - half, y1: v + half });
  }

  function fmt(v) {
    return Number.isInteger(v) ? String(v) : v.toFixed(1);
  }

  function colorOf(id) {
    return ROBOT_COLORS[(id - 1 + ROBOT_COLORS.length) % ROBOT_COLORS.length];
  }

  function drawTrails() {
    if (!$("show-trail").checked) return;
    for (const [id, points] of Object.entries(V.trails)) {
      if (points.length < 2) continue;
      ctx.beginPath();
      points.forEach(([x, y], i) => {
        const [u, v] = px(x, y);
        if (i === 0) ctx.moveTo(u, v);
        else ctx.lineTo(u, v);
      });
      ctx.strokeStyle = colorOf(Number(id));
      ctx.globalAlpha = 0.45;
      ctx.lineWidth = Math.max(1.5, view.scale / 10);
      ctx.stroke();
      ctx.globalAlpha = 1;
    }
  }

  function drawRays(r) {
    if (!$("show-ir").checked || !r.ir) return;
    const angles = (V.scene && V.scene.irAngles) || [0, 60, -60, 180];
    const theta = (r.dir * Math.PI) / 180;
    r.ir.forEach((value, k) => {
      if (value === null || value === undefined || k >= angles.length) return;
      const phi = theta + (angles[k] * Math.PI) / 180;
      const sx = r.x + ROBOT_RADIUS * Math.cos(phi);
      const sy = r.y + ROBOT_RADIUS * Math.sin(phi);
      const dist = value > 0 ? 1 / value : Infinity; // the ideal reading is 1/d (§5.2)
      const len = Math.min(dist, IR_DRAW_MAX);
      const end = px(sx + len * Math.cos(phi), sy + len * Math.sin(phi));
      ctx.strokeStyle = "rgba(220, 38, 38, 0.75)";
      ctx.lineWidth = 1;
      line(px(sx, sy), end);
      if (dist <= IR_DRAW_MAX) {
        ctx.beginPath();
        ctx.arc(end[0], end[1], 2.5, 0, 2 * Math.PI);
        ctx.fillStyle = "#dc2626";
        ctx.fill();
      }
    });
  }

  function drawRobot(r) {
    const s = view.scale;
    const [u, v] = px(r.x, r.y);
    const theta = (r.dir * Math.PI) / 180;
    ctx.beginPath();
    ctx.arc(u, v, ROBOT_RADIUS * s, 0, 2 * Math.PI);
    ctx.fillStyle = colorOf(r.id);
    ctx.globalAlpha = r.state === "Removed" ? 0.3 : 1;
    ctx.fill();
    ctx.lineWidth = r.collision ? 3 : 1;
    ctx.strokeStyle = r.collision ? "#dc2626" : "#1f2937";
    ctx.stroke();
    ctx.globalAlpha = 1;
    ctx.strokeStyle = "#ffffff";
    ctx.lineWidth = 2;
    line([u, v], px(r.x + ROBOT_RADIUS * Math.cos(theta), r.y + ROBOT_RADIUS * Math.sin(theta)));
    if (r.leds) {
      // three dots across the back of the robot: End, Returning, Visiting
      r.leds.forEach((on, k) => {
        const off = ((k - 1) * Math.PI) / 5;
        const q = px(r.x - 0.3 * Math.cos(theta + off), r.y - 0.3 * Math.sin(theta + off));
        ctx.beginPath();
        ctx.arc(q[0], q[1], Math.max(2, s * 0.08), 0, 2 * Math.PI);
        ctx.fillStyle = on ? LED_COLORS[k] : "rgba(255,255,255,0.35)";
        ctx.fill();
      });
    }
    label(String(r.id), u, v - ROBOT_RADIUS * s - 8, colorOf(r.id), 0.42);
  }

  function drawLabLayer() {
    // Walls, targets, beacons and start cells change only with the scene or the size: drawn
    // once on an offscreen canvas and copied each frame, so a lab of many walls costs one copy.
    const fresh =
      labLayer &&
      labLayer.scene === V.scene &&
      labLayer.scale === view.scale &&
      labLayer.width === canvas.width &&
      labLayer.height === canvas.height;
    if (!fresh) {
      const image = document.createElement("canvas");
      image.width = canvas.width;
      image.height = canvas.height;
      ctx = image.getContext("2d");
      ctx.setTransform(screen.getTransform());
      V.labels = [];
      try {
        drawLab();
      } finally {
        ctx = screen;
      }
      labLayer = { image, scene: V.scene, scale: view.scale, width: canvas.width, height: canvas.height, labels: V.labels };
    }
    screen.save();
    screen.setTransform(1, 0, 0, 1, 0, 0);
    screen.drawImage(labLayer.image, 0, 0);
    screen.restore();
    V.labels = labLayer.labels.slice();
  }

  function draw() {
    if (!V.scene) return;
    ctx.clearRect(0, 0, canvas.width, canvas.height);
    drawLabLayer();
    drawTrails();
    for (const r of V.state.robots) drawRays(r);
    for (const r of V.state.robots) drawRobot(r);
    V.ready = true;
  }

  // --- the score board ----------------------------------------------------------------------

  function board() {
    const sim = V.scene ? V.scene.simTime : null;
    $("time").textContent = V.state.time;
    $("simtime").textContent = sim === null ? "–" : sim;
    $("remaining").textContent = sim === null ? "" : `${Math.max(0, sim - V.state.time)} cycles remaining`;
    const body = $("scores").tBodies[0];
    body.replaceChildren(
      ...V.state.robots.map((r) => {
        const tr = document.createElement("tr");
        tr.dataset.robot = r.id;
        const leds = ["visiting", "returning", "end"].map((name, k) => {
          const on = r.leds ? r.leds[2 - k] : false;
          return `<span class="led ${name}${on ? " on" : ""}" title="${name}"></span>`;
        });
        tr.innerHTML =
          `<td><span class="swatch" style="background:${colorOf(r.id)}"></span>${r.id}</td>` +
          "<td class=name></td><td class=state></td>" +
          `<td class="num score">${Math.round(r.score)}</td><td class="num collisions">${r.collisions}</td>` +
          `<td class="leds">${r.leds ? leds.join("") : "–"}</td>`;
        tr.querySelector(".name").textContent = r.name;
        tr.querySelector(".state").textContent = r.state;
        return tr;
      })
    );
  }

  function show() {
    draw();
    board();
  }

  // --- replay ---------------------------------------------------------------------------------

  let paths = {}; // replay: robot id -> [[x, y] per frame index, or null]

  function prepareReplay() {
    paths = {};
    V.frames.forEach((f, i) => {
      for (const r of f.robots) {
        if (!paths[r.id]) paths[r.id] = new Array(V.frames.length).fill(null);
        paths[r.id][i] = [r.x, r.y];
      }
    });
    const slider = $("slider");
    slider.min = V.frames.length ? V.frames[0].t : 0;
    slider.max = V.frames.length ? V.frames[V.frames.length - 1].t : 0;
    $("replay-controls").hidden = false;
  }

  function frameAt(time) {
    // the last frame whose time is <= time (frames are in time order)
    let lo = 0;
    let hi = V.frames.length - 1;
    while (lo < hi) {
      const mid = (lo + hi + 1) >> 1;
      if (V.frames[mid].t <= time) lo = mid;
      else hi = mid - 1;
    }
    return lo;
  }

  function seek(index) {
    if (!V.frames.length) return;
    V.index = Math.max(0, Math.min(V.frames.length - 1, index));
    const f = V.frames[V.index];
    V.state = { time: f.t, robots: f.robots };
    V.trails = {};
    for (const [id, pts] of Object.entries(paths)) {
      V.trails[id] = pts.slice(0, V.index + 1).filter((p) => p !== null);
    }
    $("slider").value = f.t;
    $("cycle").textContent = `cycle ${f.t} of ${V.frames[V.frames.length - 1].t}`;
    show();
  }
  V.seek = seek;
  V.seekTime = (t) => seek(frameAt(t));

  function setPlaying(on) {
    V.playing = on && V.frames.length > 1;
    $("play").innerHTML = V.playing ? "&#10074;&#10074; Pause" : "&#9654; Play";
    if (V.playing) {
      if (V.index >= V.frames.length - 1) seek(0);
      lastTick = performance.now();
      carry = 0;
      requestAnimationFrame(tick);
    }
  }

  let lastTick = 0;
  let carry = 0; // fractional frames not yet advanced

  function tick(now) {
    if (!V.playing) return;
    const cycleMs = (V.scene && V.scene.cycleTime) || 50;
    carry += ((now - lastTick) * V.speed) / cycleMs;
    lastTick = now;
    const steps = Math.floor(carry);
    if (steps > 0) {
      carry -= steps;
      seek(V.index + steps);
      if (V.index >= V.frames.length - 1) {
        setPlaying(false);
        return;
      }
    }
    requestAnimationFrame(tick);
  }

  function cyclesText() {
    // A log has one entry per cycle from Time 0 (the start) to SimTime (spec §10): SimTime
    // cycles, SimTime + 1 entries. Counted as cycles, like the clock's "Time t / SimTime".
    if (!V.frames.length) return "no cycles logged";
    const first = V.frames[0].t;
    const last = V.frames[V.frames.length - 1].t;
    const sim = V.scene ? V.scene.simTime : last;
    const span = last - first;
    return last < sim ? `${span} of ${sim} cycles` : `${span} cycles`;
  }

  function startReplay(run) {
    V.frames = run.frames || [];
    prepareReplay();
    $("play").addEventListener("click", () => setPlaying(!V.playing));
    $("speed").addEventListener("change", (ev) => (V.speed = Number(ev.target.value)));
    $("slider").addEventListener("input", (ev) => {
      setPlaying(false);
      V.seekTime(Number(ev.target.value));
    });
    document.addEventListener("keydown", (ev) => {
      if (ev.target.tagName === "INPUT" || ev.target.tagName === "SELECT") return;
      if (ev.key === " ") {
        ev.preventDefault();
        setPlaying(!V.playing);
      } else if (ev.key === "ArrowRight") seek(V.index + 1);
      else if (ev.key === "ArrowLeft") seek(V.index - 1);
    });
    setStatus(cyclesText(), "ok");
    if (V.frames.length) seek(0);
    else show();
  }

  // --- live ----------------------------------------------------------------------------------

  let socket = null;

  function connectLive() {
    const scheme = location.protocol === "https:" ? "wss" : "ws";
    socket = new WebSocket(`${scheme}://${location.host}/ws`);
    socket.onmessage = (ev) => onLive(JSON.parse(ev.data));
    socket.onclose = () => {
      setStatus("lost the connection to the viewer server; retrying…", "bad");
      setTimeout(connectLive, 2000);
    };
  }

  function onLive(msg) {
    if (msg.type === "notice") {
      setStatus(msg.text, "bad");
      return;
    }
    if (msg.type === "init") {
      V.trails = {};
      if (msg.scene) {
        V.scene = msg.scene;
        $("title").textContent = msg.scene.lab.name;
        resize(); // the lab may have another size: the scale follows, and resize redraws
      }
    }
    for (const [id, pts] of Object.entries(msg.trail || {})) {
      (V.trails[id] = V.trails[id] || []).push(...pts);
    }
    V.state = { time: msg.t, robots: msg.robots };
    setStatus(msg.status, msg.connected ? "ok" : "bad");
    show();
  }

  function startLive() {
    $("live-controls").hidden = false;
    const send = (cmd) => {
      if (socket && socket.readyState === WebSocket.OPEN) socket.send(JSON.stringify({ cmd }));
      else setStatus("not connected to the viewer server", "bad");
    };
    $("start").addEventListener("click", () => send("start"));
    $("stop").addEventListener("click", () => send("stop"));
    connectLive();
  }

  // --- start-up --------------------------------------------------------------------------

  function begin(run) {
    V.mode = run.mode;
    $("source").textContent = run.source || "";
    if (run.error) showError(run.error, !!run.scene); // a partly read run: a warning above it
    if (run.scene) {
      V.scene = run.scene;
      $("title").textContent = run.scene.lab.name;
      resize();
    }
    if (run.mode === "live") startLive();
    else if (run.scene) startReplay(run);
    else setStatus("nothing to show", "bad");
    for (const id of ["show-trail", "show-ir"]) $(id).addEventListener("change", draw);
    window.addEventListener("resize", resize);
  }

  fetch("/api/run")
    .then((resp) => {
      if (!resp.ok) throw new Error(`the viewer server answered ${resp.status} ${resp.statusText}`);
      return resp.json();
    })
    .then(begin)
    .catch((err) => showError("Cannot load the run: " + err.message));
})();
