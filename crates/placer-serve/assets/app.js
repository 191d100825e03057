// The page: pick a scene and an object, see where the model would put it,
// edit the program, annotate where it may go, furnish one piece at a time.
// Everything the page knows is in `state`; the server holds nothing of a
// session (every call carries its scene).

import { api, decodeMask, encodeMask } from "./api.js";
import {
  LEAF_COLOURS, ORIENTATIONS, ORIENTATION_RGB, View, drawDrag, drawFootprint, drawMask, drawRoom, gridFor,
} from "./draw.js";

const $ = (id) => document.getElementById(id);
const layers = { room: $("room"), mask: $("mask"), annot: $("annot"), pointer: $("pointer") };
const ctx = Object.fromEntries(Object.entries(layers).map(([k, c]) => [k, c.getContext("2d")]));

const state = {
  info: null,
  entries: [], // {id, room_type, objects, source, scene?}: scene set for uploads
  scene: null,
  undo: [],
  view: null,
  grid: null, // the annotation grid of the scene
  mask: null, // the current program's mask, on `maskGrid`
  maskGrid: null,
  leaves: [],
  annot: null,
  shown: [true, true, true, true],
  mode: "view",
  drag: null,
  seed: 0,
  setAside: [],
};
window.placer = { state };

function status(text, error = false) {
  $("status").textContent = text;
  $("status").className = error ? "error" : "";
}

// The page is "busy" while any step is under way (steps nest: choosing a
// scene fetches it, then suggests), "ready" once none is.
let running = 0;
function mark(delta) {
  running += delta;
  document.body.dataset.state = running > 0 ? "busy" : "ready";
}

/** Runs an async step with the page marked busy; errors go to the status line. */
async function step(what, f) {
  mark(1);
  try {
    return await f();
  } catch (e) {
    status(`${what}: ${e.message}`, true);
    return undefined;
  } finally {
    mark(-1);
  }
}

// ---- scenes ---------------------------------------------------------------

function fillSceneList() {
  const filter = $("scene-filter").value.trim().toLowerCase();
  const list = $("scene-list");
  list.replaceChildren();
  for (const e of state.entries) {
    if (filter && !`${e.id} ${e.room_type}`.toLowerCase().includes(filter)) continue;
    const option = new Option(`${e.id}  (${e.room_type}, ${e.objects})`, e.id);
    list.add(option);
  }
}

function selectScene(id) {
  return step("scene", async () => {
    const entry = state.entries.find((e) => e.id === id);
    if (!entry) return;
    const scene = entry.scene || (await api.scene(id));
    state.annot = null;
    setScene(structuredClone(scene));
    state.undo = [];
    fillCategories();
    await suggest();
  });
}

function setScene(scene) {
  state.scene = scene;
  state.view = new View(scene.floor, layers.room.width, layers.room.height);
  state.grid = gridFor(scene.floor, state.info.resolution);
  if (!state.annot || state.annot.length !== 4 * state.grid.width * state.grid.height) {
    state.annot = new Uint8Array(4 * state.grid.width * state.grid.height);
  }
  const v = state.view;
  Object.assign(layers.pointer.dataset, { scale: v.scale, xmin: v.xmin, ymax: v.ymax, margin: v.margin });
  redraw();
}

function addScenes(text, origin) {
  // One scene, an array of them, or JSON lines (a scenes .jsonl file).
  let scenes;
  try {
    const whole = JSON.parse(text);
    scenes = Array.isArray(whole) ? whole : [whole];
  } catch {
    scenes = text.split("\n").filter((l) => l.trim()).map((l) => JSON.parse(l));
  }
  scenes.forEach((scene, n) => {
    scene.id = scene.id || `${origin}-${n}`;
    state.entries.unshift({ id: scene.id, room_type: scene.room_type || "?", objects: (scene.objects || []).length, source: origin, scene });
  });
  fillSceneList();
  $("scene-list").value = scenes[0].id;
  return selectScene(scenes[0].id);
}

// ---- object and program ---------------------------------------------------

function fillCategories() {
  const select = $("category");
  const previous = select.value;
  select.replaceChildren();
  const here = state.info.categories.filter((c) => c.room_types.includes(state.scene.room_type));
  const others = state.info.categories.filter((c) => !here.includes(c));
  for (const [label, list] of [["this room type", here], ["others", others]]) {
    if (!list.length) continue;
    const group = document.createElement("optgroup");
    group.label = label;
    list.forEach((c) => group.append(new Option(c.name, c.name)));
    select.append(group);
  }
  // Keep the category across scenes; else the room type's smallest piece,
  // which fits in the most places.
  const names = state.info.categories.map((c) => c.name);
  const area = (c) => c.mean_size[0] * c.mean_size[1];
  const smallest = (here.length ? here : others).reduce((a, b) => (area(b) < area(a) ? b : a));
  select.value = names.includes(previous) ? previous : smallest.name;
  setSize();
}

function setSize(size) {
  const c = state.info.categories.find((c) => c.name === $("category").value);
  const [w, d] = size || c.mean_size;
  $("width").value = w.toFixed(2);
  $("depth").value = d.toFixed(2);
}

function size() {
  return [Number($("width").value), Number($("depth").value)];
}

function body(extra = {}) {
  return { scene: state.scene, object: $("category").value, size: size(), ...extra };
}

function showAnswer(answer) {
  state.mask = decodeMask(answer.mask);
  state.maskGrid = answer.grid;
  state.leaves = answer.leaves;
  answer.counts.forEach((n, k) => { document.querySelector(`.count[data-k="${k}"]`).textContent = `${n}`; });
  $("program-error").textContent = "";
  showLeaves();
  redraw();
}

async function suggest() {
  const answer = await step("suggest", () => api.suggest(body({ seed: state.seed })));
  if (!answer) return null;
  $("program").value = answer.program;
  showAnswer(answer);
  status(`${answer.object || $("category").value}: ${answer.total} cells`);
  return answer;
}

let execTimer = null;
function programEdited() {
  clearTimeout(execTimer);
  execTimer = setTimeout(async () => {
    mark(1);
    try {
      showAnswer(await api.exec(body({ program: $("program").value })));
      status(`program: ${state.mask.reduce((a, b) => a + b, 0)} cells`);
    } catch (e) {
      // Shown under the program, where it was typed.
      $("program-error").textContent = e.message;
    } finally {
      mark(-1);
    }
  }, 250);
}

function highlights(only) {
  const lit = {};
  state.leaves.forEach((leaf, n) => {
    if (only !== undefined && n !== only) return;
    const key = `${leaf.reference.kind === "wall" ? "wall" : "obj"}${leaf.reference.index}`;
    lit[key] = lit[key] || LEAF_COLOURS[n % LEAF_COLOURS.length];
  });
  return lit;
}

function showLeaves() {
  const box = $("leaves");
  box.replaceChildren();
  state.leaves.forEach((leaf, n) => {
    const span = document.createElement("span");
    span.textContent = leaf.text;
    span.style.background = LEAF_COLOURS[n % LEAF_COLOURS.length];
    span.addEventListener("mouseenter", () => drawRoom(ctx.room, state.view, state.scene, highlights(n)));
    span.addEventListener("mouseleave", () => drawRoom(ctx.room, state.view, state.scene, highlights()));
    box.append(span);
  });
}

// ---- drawing ----------------------------------------------------------------

function redraw() {
  if (!state.scene) return;
  drawRoom(ctx.room, state.view, state.scene, highlights());
  const faint = state.mode === "annotate" ? 0.15 : 0.5;
  const painted = state.maskGrid ? drawMask(ctx.mask, state.view, state.maskGrid, state.mask, state.shown, faint) : 0;
  document.body.dataset.maskCells = painted;
  if (state.mode === "annotate") drawMask(ctx.annot, state.view, state.grid, state.annot, state.shown, 0.6);
  else ctx.annot.clearRect(0, 0, layers.annot.width, layers.annot.height);
}

function legend() {
  // Built with the DOM, not HTML: the page's CSP allows no inline styles.
  const item = (rgb, text) => {
    const swatch = Object.assign(document.createElement("span"), { className: "swatch" });
    swatch.style.background = rgb;
    const span = document.createElement("span");
    span.append(swatch, text);
    return span;
  };
  $("legend").replaceChildren(
    ...ORIENTATIONS.map((name, k) => item(`rgb(${ORIENTATION_RGB[k]})`, `front faces ${name}`)),
    item("#284aa0", "furniture (objN)"),
    item("#96581e", "door and its swing"),
    item("#c81e1e", "front arrow"),
  );
}

// ---- pointer: annotate and furnish ---------------------------------------------

function pointerCell(event) {
  const r = layers.pointer.getBoundingClientRect();
  return state.view.cell(state.grid, event.clientX - r.left, event.clientY - r.top);
}

/** Orientation a click at `cell` places with: the drawn one, else the first shown one the mask allows. */
function placingOrientation(cell) {
  const { width: w, height: h } = state.maskGrid || state.grid;
  const allowed = (k) => state.mask && state.mask[(k * h + cell[0]) * w + cell[1]];
  const order = [0, 1, 2, 3].filter((k) => state.shown[k]);
  return order.find(allowed) ?? null;
}

function onPointerMove(event) {
  if (!state.scene || state.mode === "view") return;
  const cell = pointerCell(event);
  if (state.mode === "annotate") {
    const k = Number($("annot-k").value);
    drawFootprint(ctx.pointer, state.view, state.grid, cell, k, size(), true);
    if (state.drag && cell) drawDrag(ctx.pointer, state.view, state.grid, state.drag, cell, erasing());
  } else if (cell) {
    const k = placingOrientation(cell);
    drawFootprint(ctx.pointer, state.view, state.grid, cell, k ?? 0, size(), k !== null);
  }
}

function erasing() {
  return document.querySelector('input[name="tool"]:checked').value === "erase";
}

function onPointerDown(event) {
  if (state.mode !== "annotate") return;
  state.drag = pointerCell(event);
  layers.pointer.setPointerCapture(event.pointerId);
}

function onPointerUp(event) {
  if (state.mode === "furnish") {
    const cell = pointerCell(event);
    if (cell) placeAt(cell);
    return;
  }
  if (state.mode !== "annotate" || !state.drag) return;
  const end = pointerCell(event) || state.drag;
  const k = Number($("annot-k").value);
  const { width: w, height: h } = state.grid;
  const value = erasing() ? 0 : 1;
  for (let i = Math.min(state.drag[0], end[0]); i <= Math.max(state.drag[0], end[0]); i++) {
    for (let j = Math.min(state.drag[1], end[1]); j <= Math.max(state.drag[1], end[1]); j++) {
      state.annot[(k * h + i) * w + j] = value;
    }
  }
  state.drag = null;
  updateAnnotInfo();
  redraw();
}

function updateAnnotInfo() {
  const { width: w, height: h } = state.grid;
  const counts = [0, 1, 2, 3].map((k) => state.annot.subarray(k * w * h, (k + 1) * w * h).reduce((a, b) => a + b, 0));
  $("annot-info").textContent = `annotated cells N ${counts[0]} E ${counts[1]} S ${counts[2]} W ${counts[3]}`;
}

async function saveAnnotation() {
  const id = $("annot-id").value.trim() || `${state.scene.id}-${$("category").value}`;
  $("annot-id").value = id;
  const saved = await step("save", () => api.saveAnnotation(body({ id, mask: encodeMask(state.annot, state.grid) })));
  if (!saved) return;
  status(`saved ${saved.pair} (${saved.cells} cells)`);
  document.body.dataset.saved = saved.pair;
  refreshAnnotations();
}

async function fitProgram() {
  const answer = await step("fit", () => api.fit(body({ mask: encodeMask(state.annot, state.grid) })));
  if (!answer) return;
  if (answer.program === null) {
    $("annot-info").textContent = answer.why;
    return;
  }
  $("program").value = answer.program;
  showAnswer(answer);
  $("annot-info").textContent = `best ${answer.grammar} program: F1 ${answer.f1.toFixed(3)} (precision ${answer.precision.toFixed(3)}, recall ${answer.recall.toFixed(3)})`;
}

async function refreshAnnotations() {
  if (!state.info.annotations) return;
  const list = await step("annotations", () => api.annotations());
  if (!list) return;
  const select = $("annot-list");
  select.replaceChildren(new Option("saved pairs…", ""));
  list.annotations.forEach((id) => select.add(new Option(id, id)));
}

async function reopen(id) {
  const pair = await step("reopen", () => api.annotation(id));
  if (!pair) return;
  state.entries.unshift({ id: pair.scene.id, room_type: pair.scene.room_type, objects: pair.scene.objects.length, source: "annotation", scene: pair.scene });
  fillSceneList();
  setScene(structuredClone(pair.scene));
  fillCategories();
  $("category").value = pair.object;
  setSize(pair.size);
  state.annot = decodeMask(pair.mask);
  $("annot-id").value = pair.id;
  updateAnnotInfo();
  await suggest();
}

// ---- furnishing -------------------------------------------------------------

function placeAt(cell) {
  const k = placingOrientation(cell);
  if (k === null) {
    status("the program allows no shown orientation at that cell", true);
    return;
  }
  const g = state.grid;
  addPiece({
    category: $("category").value,
    size: size(),
    position: [g.xmin + (cell[1] + 0.5) * g.resolution, g.ymin + (cell[0] + 0.5) * g.resolution],
    heading: 90 * k,
  });
}

async function addPiece(piece) {
  state.undo.push(structuredClone(state.scene));
  state.scene.objects.push(piece);
  state.setAside = [];
  setScene(state.scene);
  status(`placed ${piece.category} (obj${state.scene.objects.length - 1})`);
  if ($("auto-next").checked) await nextPiece();
  else await suggest();
}

async function nextPiece() {
  for (let tries = 0; tries < 12; tries++) {
    const next = await step("next", () => api.next({ scene: state.scene, seed: state.seed++, set_aside: state.setAside }));
    if (!next) return;
    if (next.category === null) {
      $("furnish-info").textContent = "the model would stop here: the room is done";
      return;
    }
    $("category").value = next.category;
    setSize(next.size);
    const answer = await suggest();
    if (answer && answer.total > 0) {
      $("furnish-info").textContent = `next: ${next.category} ${next.size.map((v) => v.toFixed(2)).join(" x ")} m`;
      return;
    }
    state.setAside.push(next.category);
  }
}

async function autoPlace() {
  const answer = await step("place", () => api.place(body({ seed: state.seed++ })));
  if (!answer) return;
  if (answer.object === null) {
    status(`no room for ${$("category").value}`, true);
    state.setAside.push($("category").value);
    return;
  }
  await addPiece(answer.object);
}

async function undo() {
  const previous = state.undo.pop();
  if (!previous) return;
  setScene(previous);
  status(`undone: ${previous.objects.length} objects`);
  await suggest();
}

// ---- wiring -----------------------------------------------------------------

function setMode(mode) {
  state.mode = mode;
  $("annotate-tools").hidden = mode !== "annotate";
  $("furnish-tools").hidden = mode !== "furnish";
  ctx.pointer.clearRect(0, 0, layers.pointer.width, layers.pointer.height);
  if (mode === "annotate") updateAnnotInfo();
  redraw();
}

function wire() {
  $("scene-filter").addEventListener("input", fillSceneList);
  $("scene-list").addEventListener("change", (e) => selectScene(e.target.value));
  $("category").addEventListener("change", () => { setSize(); suggest(); });
  $("suggest").addEventListener("click", suggest);
  $("program").addEventListener("input", programEdited);
  document.querySelectorAll("#orientations input").forEach((box) => box.addEventListener("change", () => {
    state.shown[Number(box.dataset.k)] = box.checked;
    redraw();
  }));
  $("show-all").addEventListener("click", () => {
    document.querySelectorAll("#orientations input").forEach((box) => { box.checked = true; });
    state.shown = [true, true, true, true];
    redraw();
  });
  document.querySelectorAll('input[name="mode"]').forEach((r) => r.addEventListener("change", () => setMode(r.value)));
  layers.pointer.addEventListener("pointermove", onPointerMove);
  layers.pointer.addEventListener("pointerdown", onPointerDown);
  layers.pointer.addEventListener("pointerup", onPointerUp);
  layers.pointer.addEventListener("pointerleave", () => ctx.pointer.clearRect(0, 0, layers.pointer.width, layers.pointer.height));
  $("annot-clear").addEventListener("click", () => { state.annot.fill(0); updateAnnotInfo(); redraw(); });
  $("annot-save").addEventListener("click", saveAnnotation);
  $("annot-fit").addEventListener("click", fitProgram);
  $("annot-list").addEventListener("change", (e) => e.target.value && reopen(e.target.value));
  $("next-piece").addEventListener("click", nextPiece);
  $("auto-place").addEventListener("click", autoPlace);
  $("undo").addEventListener("click", undo);
  $("upload").addEventListener("change", async (e) => {
    const file = e.target.files[0];
    if (file) await step("upload", async () => addScenes(await file.text(), file.name));
  });
  $("load-pasted").addEventListener("click", () => step("paste", () => addScenes($("paste").value, "pasted")));
  $("download").addEventListener("click", () => {
    const blob = new Blob([JSON.stringify(state.scene)], { type: "application/json" });
    const a = Object.assign(document.createElement("a"), { href: URL.createObjectURL(blob), download: `${state.scene.id}.json` });
    a.click();
  });
}

async function start() {
  wire();
  legend();
  state.info = await step("info", () => api.info());
  if (!state.info) return;
  $("model-name").textContent = `model: ${state.info.model}`;
  if (!state.info.annotations) {
    $("annot-save").disabled = true;
    $("annot-save").title = "start placer serve with --annotations DIR to save";
  }
  if (state.info.synthesis !== true) {
    ["next-piece", "auto-place"].forEach((id) => { $(id).disabled = true; $(id).title = state.info.synthesis.missing; });
  }
  const list = await step("scenes", () => api.scenes());
  state.entries = list ? list.scenes : [];
  fillSceneList();
  refreshAnnotations();
  if (state.entries.length) {
    $("scene-list").value = state.entries[0].id;
    await selectScene(state.entries[0].id);
  }
}

step("start", start);
