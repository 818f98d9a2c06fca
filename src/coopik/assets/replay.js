/* coopik replay page: draws the frames coopik.replay precomputed (no kinematics here).
 * Needs the global THREE (the vendored three.js subset) and the JSON in
 * <script id="coopik-replay-data">. Positions arrive in integer millimetres, quaternions as
 * integers scaled by 1e4 ([x, y, z, w]).
 */
(function () {
  "use strict";

  const D = JSON.parse(document.getElementById("coopik-replay-data").textContent);
  const F = D.frames;
  const N = F.t.length;
  const T0 = F.t[0];
  const T1 = F.t[N - 1];
  const MM = 0.001;
  const QS = 1e-4;
  const root = document.documentElement;
  const byId = (id) => document.getElementById(id);

  const ARM_COLOURS = { 0: 0x7f7f7f, 1: 0x1f77b4, 2: 0xff7f0e };
  const PALE_COLOURS = { 0: 0xc7c7c7, 1: 0x9ecae1, 2: 0xfdc38d }; // capsules without a sensor
  const AXIS_COLOURS = [0xe53935, 0x43a047, 0x1e63d6];
  const HOT = 0xd62728;
  const OBSTACLE = 0x8c8c8c;
  const GHOST = 0x9467bd;

  const state = { frame: -1, time: T0, playing: false, speed: 1, loop: false, last: null };
  let scene3d = null;

  // ---------------------------------------------------------------------------------- 3D view

  function makeScene(canvas, box) {
    const renderer = new THREE.WebGLRenderer({ canvas: canvas, antialias: true });
    renderer.setPixelRatio(Math.min(window.devicePixelRatio || 1, 2));
    renderer.setClearColor(0xf3f4f6, 1);
    const scene = new THREE.Scene();
    scene.add(new THREE.HemisphereLight(0xffffff, 0x8a94a6, 1.7));
    const sun = new THREE.DirectionalLight(0xffffff, 1.6);
    sun.position.set(1, -1.5, 2.5);
    scene.add(sun);

    const b = D.bounds;
    const centre = new THREE.Vector3(b.center[0], b.center[1], b.center[2]);
    const camera = new THREE.PerspectiveCamera(40, 1, 0.01, 100 * b.radius);
    camera.up.set(0, 0, 1);
    const away = new THREE.Vector3(0.45, -1, 0.6).normalize();
    const distance = (0.9 * b.radius) / Math.sin(((40 / 2) * Math.PI) / 180);
    camera.position.copy(centre).addScaledVector(away, distance);
    const controls = new THREE.OrbitControls(camera, canvas);
    controls.target.copy(centre);
    controls.update();

    const size = Math.max(1, Math.ceil(2.5 * b.radius * 2) / 2);
    const grid = new THREE.GridHelper(size * 2, Math.round(size * 2 * 5), 0xb0b4bb, 0xd9dce1);
    grid.rotation.x = Math.PI / 2; // three's grid lies in x-z; the world floor is x-y
    grid.position.set(centre.x, centre.y, b.floor);
    scene.add(grid);

    // One geometry per primitive, shared by every mesh; one material per colour.
    const cylinder = new THREE.CylinderGeometry(1, 1, 1, 24, 1, true);
    const sphere = new THREE.SphereGeometry(1, 24, 16);
    const box1 = new THREE.BoxGeometry(1, 1, 1);
    const lambert = (colour, opacity) =>
      new THREE.MeshLambertMaterial({
        color: colour,
        transparent: opacity < 1,
        opacity: opacity,
        depthWrite: opacity >= 1,
      });
    const armMaterial = {};
    const paleMaterial = {};
    for (const arm of Object.keys(ARM_COLOURS)) {
      armMaterial[arm] = lambert(ARM_COLOURS[arm], 1);
      paleMaterial[arm] = lambert(PALE_COLOURS[arm], 1);
    }
    const hotMaterial = lambert(HOT, 1);
    const obstacleMaterial = lambert(OBSTACLE, 0.55);
    const hotObstacleMaterial = lambert(HOT, 0.55);

    function capsule(material) {
      const group = new THREE.Group();
      const body = new THREE.Mesh(cylinder, material);
      const capA = new THREE.Mesh(sphere, material);
      const capB = new THREE.Mesh(sphere, material);
      group.add(body, capA, capB);
      scene.add(group);
      return { group: group, body: body, a: capA, b: capB, material: material };
    }
    const va = new THREE.Vector3();
    const vb = new THREE.Vector3();
    const dir = new THREE.Vector3();
    const Y = new THREE.Vector3(0, 1, 0);
    function placeCapsule(c, seg, o, radius) {
      va.set(seg[o] * MM, seg[o + 1] * MM, seg[o + 2] * MM);
      vb.set(seg[o + 3] * MM, seg[o + 4] * MM, seg[o + 5] * MM);
      dir.subVectors(vb, va);
      const length = dir.length();
      c.body.visible = length > 1e-6;
      if (c.body.visible) {
        c.body.position.addVectors(va, vb).multiplyScalar(0.5);
        c.body.quaternion.setFromUnitVectors(Y, dir.divideScalar(length));
        c.body.scale.set(radius, length, radius);
      }
      c.a.position.copy(va);
      c.b.position.copy(vb);
      c.a.scale.setScalar(radius);
      c.b.scale.setScalar(radius);
    }
    function paint(c, material) {
      if (c.material !== material) {
        c.body.material = c.a.material = c.b.material = material;
        c.material = material;
      }
    }

    const sensors = D.sensors.map((s) => capsule(armMaterial[s.arm] || armMaterial[0]));
    const unwatched = D.unwatched.map((s) => capsule(paleMaterial[s.arm] || paleMaterial[0]));

    // The robots' visual meshes: one geometry per embedded mesh, one three.js mesh per visual.
    // The subset exports no BufferGeometry: it is BoxGeometry's parent class, and the float
    // attribute class is that of a box's positions.
    const BufferGeometry = Object.getPrototypeOf(THREE.BoxGeometry);
    const FloatAttribute = box1.getAttribute("position").constructor;
    const meshGeometries = D.meshes.map((m) => {
      const g = new BufferGeometry();
      const v = new Float32Array(m.vertices.length);
      for (let i = 0; i < v.length; i++) v[i] = m.vertices[i] * D.mesh_unit;
      g.setAttribute("position", new FloatAttribute(v, 3));
      g.setIndex(m.faces);
      g.computeVertexNormals();
      return g;
    });
    const meshMaterial = (colour) =>
      new THREE.MeshLambertMaterial({
        color: colour, transparent: true, opacity: 0.45, depthWrite: false, flatShading: true,
      });
    const visualMaterial = {};
    for (const arm of Object.keys(ARM_COLOURS)) visualMaterial[arm] = meshMaterial(ARM_COLOURS[arm]);
    const hotVisualMaterial = meshMaterial(HOT);
    const visuals = D.visuals.map((v) => {
      const mesh = new THREE.Mesh(meshGeometries[v.mesh], visualMaterial[v.arm] || visualMaterial[0]);
      scene.add(mesh);
      return mesh;
    });
    root.dataset.meshes = String(visuals.length);
    function showShapes(capsules, meshes) {
      for (const c of sensors.concat(unwatched)) c.group.visible = capsules;
      for (const m of visuals) m.visible = meshes;
    }

    const obstacles = D.obstacles.map((o) => {
      if (o.type === "box") {
        const mesh = new THREE.Mesh(box1, obstacleMaterial);
        mesh.position.set(o.center[0] * MM, o.center[1] * MM, o.center[2] * MM);
        mesh.quaternion.set(o.quaternion[0], o.quaternion[1], o.quaternion[2], o.quaternion[3]);
        mesh.quaternion.normalize();
        mesh.scale.set(2 * o.half_extents[0] * MM, 2 * o.half_extents[1] * MM,
          2 * o.half_extents[2] * MM);
        scene.add(mesh);
        return { meshes: [mesh], material: obstacleMaterial };
      }
      const c = capsule(obstacleMaterial);
      const ends = o.type === "sphere" ? o.center.concat(o.center) : o.a.concat(o.b);
      placeCapsule(c, ends, 0, o.radius);
      return { meshes: [c.body, c.a, c.b], material: obstacleMaterial };
    });

    // A frame: three thin rods along its x (red), y (green) and z (blue) axes.
    const rod = new THREE.CylinderGeometry(1, 1, 1, 10, 1, false);
    const axisMaterials = (opacity) =>
      AXIS_COLOURS.map(
        (colour) =>
          new THREE.MeshBasicMaterial({
            color: colour,
            transparent: opacity < 1,
            opacity: opacity,
            depthWrite: opacity >= 1,
          }),
      );
    function frame(length, radius, materials) {
      const group = new THREE.Group();
      const turns = [[0, 0, -Math.PI / 2], [0, 0, 0], [Math.PI / 2, 0, 0]];
      for (let i = 0; i < 3; i++) {
        const mesh = new THREE.Mesh(rod, materials[i]);
        mesh.rotation.set(turns[i][0], turns[i][1], turns[i][2]);
        mesh.position.setComponent(i, length / 2);
        mesh.scale.set(radius, length, radius);
        group.add(mesh);
      }
      scene.add(group);
      return group;
    }
    const solidAxes = axisMaterials(1);
    const hands = [0, 1].map(() => frame(0.1, 0.004, solidAxes));
    const ghostAxes = axisMaterials(0.4);
    const ghostMaterial = new THREE.MeshBasicMaterial({
      color: GHOST, transparent: true, opacity: 0.5, depthWrite: false,
    });
    const ghosts = D.target_hands.map(() => {
      const group = frame(0.15, 0.003, ghostAxes);
      const dot = new THREE.Mesh(sphere, ghostMaterial);
      dot.scale.setScalar(0.014);
      group.add(dot);
      return group;
    });
    function pose(object, p) {
      object.position.set(p[0] * MM, p[1] * MM, p[2] * MM);
      object.quaternion.set(p[3] * QS, p[4] * QS, p[5] * QS, p[6] * QS).normalize();
    }

    function show(k) {
      const seg = F.capsules_mm[k];
      const hot = new Set(F.hot_capsules[k]);
      for (let s = 0; s < sensors.length; s++) {
        placeCapsule(sensors[s], seg, 6 * s, D.sensors[s].radius);
        paint(sensors[s], hot.has(s) ? hotMaterial : armMaterial[D.sensors[s].arm] || armMaterial[0]);
      }
      const extra = F.unwatched_mm[k];
      for (let s = 0; s < unwatched.length; s++) {
        placeCapsule(unwatched[s], extra, 6 * s, D.unwatched[s].radius);
      }
      const hotObstacles = new Set(F.hot_obstacles[k]);
      obstacles.forEach((o, i) => {
        const material = hotObstacles.has(i) ? hotObstacleMaterial : obstacleMaterial;
        if (o.material !== material) {
          for (const mesh of o.meshes) mesh.material = material;
          o.material = material;
        }
      });
      const hotLinks = new Set(F.hot_capsules[k].map((s) => D.sensors[s].link));
      visuals.forEach((m, i) => {
        pose(m, F.visuals[k][i]);
        const arm = D.visuals[i].arm;
        m.material = hotLinks.has(D.visuals[i].link) ? hotVisualMaterial : visualMaterial[arm] || visualMaterial[0];
      });
      pose(hands[0], F.hands[k][0]);
      pose(hands[1], F.hands[k][1]);
      ghosts.forEach((g, i) => pose(g, F.targets[k][i]));
    }

    function resize() {
      const w = Math.max(1, box.clientWidth);
      const h = Math.max(1, box.clientHeight);
      renderer.setSize(w, h, false);
      camera.aspect = w / h;
      camera.updateProjectionMatrix();
    }

    let dirty = true;
    controls.addEventListener("change", () => { dirty = true; });
    return {
      show: show,
      showShapes: showShapes,
      resize: resize,
      invalidate: () => { dirty = true; },
      render: (force) => {
        if (dirty || force) {
          renderer.render(scene, camera);
          dirty = false;
        }
      },
    };
  }

  // ------------------------------------------------------------------------------------ plots

  function niceTicks(lo, hi, count) {
    const span = hi - lo;
    if (!(span > 0)) return [lo];
    const raw = span / count;
    const mag = Math.pow(10, Math.floor(Math.log10(raw)));
    const step = [1, 2, 5, 10].map((m) => m * mag).find((s) => s >= raw) || 10 * mag;
    const ticks = [];
    for (let v = Math.ceil(lo / step) * step; v <= hi + 1e-9 * span; v += step) {
      ticks.push(Math.abs(v) < 1e-12 ? 0 : v);
    }
    return ticks;
  }

  function label(v) {
    return Math.abs(v) >= 100 || v === 0 ? String(Math.round(v)) : String(+v.toPrecision(3));
  }

  function makePlot(container, ts, ys, limit) {
    const W = 280, H = 144, L = 40, R = 8, TOP = 8, B = 32;
    const finite = ys.filter((v) => v !== null);
    if (finite.length === 0) {
      container.textContent = "no data (nothing watched)";
      return { set: () => {} };
    }
    let lo = Math.min(0, ...finite);
    let hi = Math.max(0, limit || 0, ...finite);
    const pad = 0.06 * (hi - lo || 1);
    lo -= pad;
    hi += pad;
    const tSpan = T1 - T0 || 1;
    const x = (t) => L + ((t - T0) / tSpan) * (W - L - R);
    const y = (v) => TOP + ((hi - v) / (hi - lo)) * (H - TOP - B);
    const parts = [];
    parts.push(`<rect class="bad" x="${L}" y="${y(0)}" width="${W - L - R}" height="${Math.max(0, y(lo) - y(0))}"/>`);
    for (const v of niceTicks(lo, hi, 4)) {
      parts.push(`<line class="grid" x1="${L}" x2="${W - R}" y1="${y(v)}" y2="${y(v)}"/>`);
      parts.push(`<text x="${L - 4}" y="${y(v) + 3}" text-anchor="end">${label(v)}</text>`);
    }
    for (const t of niceTicks(T0, T1, 5)) {
      parts.push(`<text x="${x(t)}" y="${H - B + 13}" text-anchor="middle">${label(t)}</text>`);
    }
    parts.push(`<text class="x-label" x="${(L + W - R) / 2}" y="${H - 3}" text-anchor="middle">time (s)</text>`);
    parts.push(`<line class="zero" x1="${L}" x2="${W - R}" y1="${y(0)}" y2="${y(0)}"/>`);
    if (limit > 0) {
      parts.push(`<line class="limit" x1="${L}" x2="${W - R}" y1="${y(limit)}" y2="${y(limit)}"/>`);
    }
    let d = "";
    let pen = "M";
    ts.forEach((t, i) => {
      if (ys[i] === null) {
        pen = "M";
        return;
      }
      d += `${pen}${x(t).toFixed(1)},${y(ys[i]).toFixed(1)}`;
      pen = "L";
    });
    parts.push(`<path class="curve" d="${d}"/>`);
    parts.push(`<line class="axis" x1="${L}" x2="${L}" y1="${TOP}" y2="${H - B}"/>`);
    parts.push(`<line class="axis" x1="${L}" x2="${W - R}" y1="${H - B}" y2="${H - B}"/>`);
    parts.push(`<line class="cursor" x1="${L}" x2="${L}" y1="${TOP}" y2="${H - B}"/>`);
    parts.push(`<circle class="dot" r="3" cx="${L}" cy="${y(0)}"/>`);
    container.innerHTML = `<svg viewBox="0 0 ${W} ${H}" role="img">${parts.join("")}</svg>`;
    const svg = container.firstChild;
    const cursor = svg.querySelector(".cursor");
    const dot = svg.querySelector(".dot");
    svg.addEventListener("click", (event) => {
      const box = svg.getBoundingClientRect();
      const px = ((event.clientX - box.left) / box.width) * W;
      pause();
      seekTime(T0 + ((px - L) / (W - L - R)) * tSpan);
    });
    return {
      set: (t, v) => {
        cursor.setAttribute("x1", x(t));
        cursor.setAttribute("x2", x(t));
        dot.setAttribute("cx", x(t));
        dot.style.display = v === null ? "none" : "";
        if (v !== null) dot.setAttribute("cy", y(v));
      },
    };
  }

  // ------------------------------------------------------------------------------- readouts

  const slider = byId("slider");
  const clock = byId("clock");
  const playButton = byId("play");
  const readout = byId("readout");
  const distancePlot = makePlot(byId("plot-distance"), D.curves.t, D.curves.min_distance,
    D.activation_distance);
  const marginPlot = makePlot(byId("plot-margin"), D.curves.t, D.curves.joint_margin, 0);

  function fmt(v, digits, unit) {
    return v === null ? "n/a" : `${v.toFixed(digits)} ${unit}`;
  }

  function line(text, hot) {
    const div = document.createElement("div");
    div.textContent = text;
    if (hot) div.className = "hot";
    div.title = text;
    return div;
  }

  function showReadout(k) {
    const pair = F.closest_pair[k] >= 0 ? D.pair_labels[F.closest_pair[k]].replace("|", " | ") : "none";
    const d = F.min_distance[k];
    const m = F.joint_margin[k];
    const hotCount = F.hot_capsules[k].length + F.hot_obstacles[k].length;
    const act = D.activation_distance > 0 ? `within ${D.activation_distance} m` : "in contact";
    readout.replaceChildren(
      line(`state ${F.state[k]} of ${D.recorded_states - 1}, frame ${k + 1}/${N}`),
      line(`min distance ${fmt(d, 4, "m")}`, d !== null && d <= D.activation_distance),
      line(`closest: ${pair}`),
      line(`joint margin ${fmt(m, 4, "rad")} (${D.joints[F.margin_joint[k]]})`, m !== null && m < 0),
      line(hotCount ? `${hotCount} shapes ${act}` : `no pair ${act}`, hotCount > 0),
    );
    // Long names wrap onto more lines on some frames: the readout only ever grows, so the
    // plots below it do not jump up and down during playback.
    readout.style.minHeight = `${readout.offsetHeight}px`;  // offsetHeight >= the min-height
  }

  function legend() {
    const items = [
      [ARM_COLOURS[1], `arm 1 (hand ${D.hands[0]})`],
      [ARM_COLOURS[2], `arm 2 (hand ${D.hands[1]})`],
      [HOT, D.activation_distance > 0
        ? `pair closer than ${D.activation_distance} m` : "pair in contact"],
    ];
    if (D.sensors.concat(D.unwatched).some((s) => s.arm === 0)) {
      items.splice(2, 0, [ARM_COLOURS[0], "moved by both arms (torso) or neither"]);
    }
    if (D.unwatched.length) items.push([PALE_COLOURS[1], "capsule without a sensor (not watched)"]);
    if (D.obstacles.length) items.push([OBSTACLE, "obstacle"]);
    if (D.target_hands.length) {
      items.push([GHOST, `target of hand ${D.target_hands.join(", ")} (ghost frame)`]);
    }
    const ul = byId("legend");
    for (const [colour, text] of items) {
      const li = document.createElement("li");
      const swatch = document.createElement("span");
      swatch.className = "swatch";
      swatch.style.background = "#" + colour.toString(16).padStart(6, "0");
      li.append(swatch, text);
      ul.append(li);
    }
    const li = document.createElement("li");
    li.textContent = "hand axes: x red, y green, z blue";
    ul.append(li);
    if (D.visuals.length) {
      const note = document.createElement("li");
      note.textContent = `${D.visuals.length} visual meshes (translucent, red with their link)`;
      ul.append(note);
    }
    const warnings = byId("mesh-warnings");
    if (D.mesh_warnings.length) {
      warnings.hidden = false;
      const title = document.createElement("li");
      title.className = "title";
      title.textContent = `${D.mesh_warnings.length} visual meshes not drawn:`;
      warnings.append(title);
      for (const w of D.mesh_warnings) {
        const item = document.createElement("li");
        item.textContent = w;
        warnings.append(item);
      }
    }
    root.dataset.meshWarnings = String(D.mesh_warnings.length);
  }

  // ------------------------------------------------------------------------------- transport

  function frameAt(t) {
    let lo = 0;
    let hi = N - 1;
    if (t <= F.t[0]) return 0;
    while (lo < hi) {
      const mid = (lo + hi + 1) >> 1;
      if (F.t[mid] <= t + 1e-9) lo = mid;
      else hi = mid - 1;
    }
    return lo;
  }

  function showFrame(k) {
    if (k === state.frame) return;
    state.frame = k;
    slider.value = String(k);
    clock.textContent = `t = ${F.t[k].toFixed(3)} s / ${T1.toFixed(3)} s`;
    distancePlot.set(F.t[k], F.min_distance[k]);
    marginPlot.set(F.t[k], F.joint_margin[k]);
    showReadout(k);
    if (scene3d) {
      scene3d.show(k);
      scene3d.invalidate();
    }
    root.dataset.frame = String(k);
  }

  function seekTime(t) {
    state.time = Math.min(Math.max(t, T0), T1);
    showFrame(frameAt(state.time));
  }

  function seekFrame(k) {
    k = Math.min(Math.max(Math.round(k), 0), N - 1);
    state.time = F.t[k];
    showFrame(k);
  }

  function play() {
    if (state.time >= T1) seekTime(T0);
    state.playing = true;
    state.last = null;
    playButton.textContent = "Pause";
  }

  function pause() {
    state.playing = false;
    playButton.textContent = "Play";
  }

  function tick(now) {
    if (state.playing) {
      if (state.last !== null) {
        let t = state.time + ((now - state.last) / 1000) * state.speed;
        if (t >= T1) {
          if (state.loop && T1 > T0) t = T0 + ((t - T0) % (T1 - T0));
          else {
            t = T1;
            pause();
          }
        }
        seekTime(t);
      }
      state.last = now;
    }
    if (scene3d) scene3d.render(false);
    requestAnimationFrame(tick);
  }

  const speeds = [0.1, 0.25, 0.5, 1, 2, 4];
  const speedSelect = byId("speed");
  for (const s of speeds) {
    const option = document.createElement("option");
    option.value = String(s);
    option.textContent = `${s}x`;
    speedSelect.append(option);
  }
  function setSpeed(s) {
    state.speed = s > 0 && Number.isFinite(s) ? s : 1;
    if (!speeds.includes(state.speed)) {
      const option = document.createElement("option");
      option.value = option.textContent = String(state.speed);
      speedSelect.append(option);
    }
    speedSelect.value = String(state.speed);
  }
  speedSelect.addEventListener("change", () => setSpeed(Number(speedSelect.value)));
  byId("loop").addEventListener("change", (e) => { state.loop = e.target.checked; });
  const showMeshes = byId("show-meshes");
  const showCapsules = byId("show-capsules");
  function shapesChanged() {
    if (scene3d) {
      scene3d.showShapes(showCapsules.checked, showMeshes.checked);
      scene3d.render(true);
    }
  }
  if (D.visuals.length) {
    for (const id of ["mesh-toggle", "capsule-toggle"]) byId(id).hidden = false;
  }
  showMeshes.addEventListener("change", shapesChanged);
  showCapsules.addEventListener("change", shapesChanged);
  playButton.addEventListener("click", () => (state.playing ? pause() : play()));
  slider.max = String(N - 1);
  slider.addEventListener("input", () => {
    pause();
    seekFrame(Number(slider.value));
  });
  document.addEventListener("keydown", (e) => {
    const t = e.target;
    if (t instanceof HTMLSelectElement || (t instanceof HTMLInputElement && t.type !== "range")) {
      return;
    }
    if (e.key === " ") {
      e.preventDefault();
      state.playing ? pause() : play();
    } else if (e.key === "ArrowRight" || e.key === "ArrowLeft") {
      e.preventDefault();
      pause();
      seekFrame(state.frame + (e.key === "ArrowRight" ? 1 : -1));
    } else if (e.key === "Home" || e.key === "End") {
      e.preventDefault();
      pause();
      seekFrame(e.key === "Home" ? 0 : N - 1);
    }
  });

  function fromFragment() {
    const params = new URLSearchParams(location.hash.replace(/^#/, ""));
    if (params.has("speed")) setSpeed(Number(params.get("speed")));
    if (params.has("loop")) {
      state.loop = true;
      byId("loop").checked = true;
    }
    if (params.has("meshes")) showMeshes.checked = params.get("meshes") !== "0";
    if (params.has("capsules")) showCapsules.checked = params.get("capsules") !== "0";
    shapesChanged();
    if (params.has("frame")) seekFrame(Number(params.get("frame")));
    else seekTime(params.has("t") ? Number(params.get("t")) || T0 : T0);
    if (params.has("play")) play();
    else pause();
  }

  // ------------------------------------------------------------------------------------ start

  legend();
  try {
    scene3d = makeScene(byId("scene"), byId("view"));
    scene3d.resize();
    root.dataset.webgl = "ok";
  } catch (err) {
    scene3d = null;
    root.dataset.webgl = "unavailable";
    const status = byId("status");
    status.hidden = false;
    status.textContent = `The 3D view needs WebGL, which this browser did not give: ${err.message}`;
  }
  setSpeed(1);
  fromFragment();
  window.addEventListener("hashchange", fromFragment);
  if (scene3d) {
    new ResizeObserver(() => {
      scene3d.resize();
      scene3d.render(true);
    }).observe(byId("view"));
    scene3d.render(true);
  }
  window.coopikReplay = {
    data: D,
    seek: (t) => { pause(); seekTime(t); if (scene3d) scene3d.render(true); },
    seekFrame: (k) => { pause(); seekFrame(k); if (scene3d) scene3d.render(true); },
    play: play,
    pause: pause,
    get time() { return state.time; },
    get frame() { return state.frame; },
  };
  root.dataset.ready = "1";
  requestAnimationFrame(tick);
})();
