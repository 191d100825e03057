// Drawing a room top-down to scale, north up, and masks over it.
// World: metres, x east, y north (shared/spec/scene-format.md). A View maps
// world to canvas pixels; the mask grid is the spec's: cell (i, j) centred
// at (xmin + (j + 0.5) r, ymin + (i + 0.5) r), row 0 the southmost.

export const ORIENTATIONS = ["N", "E", "S", "W"];
// The PNGs' colours, per orientation the query's front faces.
export const ORIENTATION_RGB = [[0, 150, 0], [0, 160, 200], [220, 120, 0], [160, 0, 160]];
export const LEAF_COLOURS = ["#d62728", "#1f77b4", "#9467bd", "#e377c2", "#17becf", "#bcbd22", "#8c564b", "#ff7f0e"];

const MARGIN = 44;

/** The mask grid of a floor at resolution r (the spec's formula). */
export function gridFor(floor, r) {
  const xs = floor.map((p) => p[0]);
  const ys = floor.map((p) => p[1]);
  const xmin = Math.min(...xs);
  const ymin = Math.min(...ys);
  return {
    xmin, ymin, resolution: r,
    width: Math.ceil((Math.max(...xs) - xmin) / r - 1e-9),
    height: Math.ceil((Math.max(...ys) - ymin) / r - 1e-9),
  };
}

/** World-to-pixel mapping that fits the floor in a canvas of w x h. */
export class View {
  constructor(floor, w, h) {
    const xs = floor.map((p) => p[0]);
    const ys = floor.map((p) => p[1]);
    this.xmin = Math.min(...xs);
    this.ymax = Math.max(...ys);
    const bw = Math.max(Math.max(...xs) - this.xmin, 1e-6);
    const bh = Math.max(this.ymax - Math.min(...ys), 1e-6);
    this.scale = Math.min((w - 2 * MARGIN) / bw, (h - 2 * MARGIN) / bh);
    this.margin = MARGIN;
  }
  px(x, y) {
    return [this.margin + (x - this.xmin) * this.scale, this.margin + (this.ymax - y) * this.scale];
  }
  world(px, py) {
    return [this.xmin + (px - this.margin) / this.scale, this.ymax - (py - this.margin) / this.scale];
  }
  /** The grid cell [i, j] under a pixel, or null outside the grid. */
  cell(grid, px, py) {
    const [x, y] = this.world(px, py);
    const j = Math.floor((x - grid.xmin) / grid.resolution);
    const i = Math.floor((y - grid.ymin) / grid.resolution);
    return i >= 0 && j >= 0 && i < grid.height && j < grid.width ? [i, j] : null;
  }
}

/** Corners of an object's footprint (world), back-left first. */
export function corners(o) {
  const h = (o.heading * Math.PI) / 180;
  const f = [Math.sin(h), Math.cos(h)];
  const r = [Math.cos(h), -Math.sin(h)];
  const [hw, hd] = [o.size[0] / 2, o.size[1] / 2];
  const at = (sr, sf) => [o.position[0] + sr * hw * r[0] + sf * hd * f[0], o.position[1] + sr * hw * r[1] + sf * hd * f[1]];
  return [at(-1, -1), at(1, -1), at(1, 1), at(-1, 1)];
}

function path(ctx, view, points) {
  ctx.beginPath();
  points.forEach((p, n) => {
    const [x, y] = view.px(p[0], p[1]);
    if (n === 0) ctx.moveTo(x, y);
    else ctx.lineTo(x, y);
  });
  ctx.closePath();
}

function label(ctx, text, x, y, size, colour, halo = "rgba(255,255,255,0.85)") {
  ctx.font = `${size}px sans-serif`;
  ctx.textAlign = "center";
  ctx.textBaseline = "middle";
  if (halo) {
    ctx.lineWidth = 3;
    ctx.strokeStyle = halo;
    ctx.strokeText(text, x, y);
  }
  ctx.fillStyle = colour;
  ctx.fillText(text, x, y);
}

/**
 * The room: floor, walls with indices, doors with swing, furniture with
 * category labels, object indices and front arrows. `highlight` maps
 * "wall3" / "obj2" to a colour (the program's leaves).
 */
export function drawRoom(ctx, view, scene, highlight = {}) {
  const { width, height } = ctx.canvas;
  ctx.clearRect(0, 0, width, height);
  ctx.fillStyle = "#5a5a5a";
  ctx.fillRect(0, 0, width, height);
  path(ctx, view, scene.floor);
  ctx.fillStyle = "#ebe8e1";
  ctx.fill();
  drawWalls(ctx, view, scene.floor, highlight);
  scene.objects.forEach((o, n) => drawObject(ctx, view, o, n, highlight[`obj${n}`]));
  drawScale(ctx, view);
}

function drawWalls(ctx, view, floor, highlight) {
  const centre = floor.reduce((c, p) => [c[0] + p[0] / floor.length, c[1] + p[1] / floor.length], [0, 0]);
  const [mx, my] = view.px(centre[0], centre[1]);
  floor.forEach((a, i) => {
    const b = floor[(i + 1) % floor.length];
    const [ax, ay] = view.px(a[0], a[1]);
    const [bx, by] = view.px(b[0], b[1]);
    const lit = highlight[`wall${i}`];
    ctx.strokeStyle = lit || "#111";
    ctx.lineWidth = lit ? 7 : 3;
    ctx.beginPath();
    ctx.moveTo(ax, ay);
    ctx.lineTo(bx, by);
    ctx.stroke();
    // Just outside the floor: along the edge's normal, away from the centre.
    const len = Math.hypot(bx - ax, by - ay) || 1;
    let [nx, ny] = [-(by - ay) / len, (bx - ax) / len];
    const [cx, cy] = [(ax + bx) / 2, (ay + by) / 2];
    if (nx * (cx - mx) + ny * (cy - my) < 0) [nx, ny] = [-nx, -ny];
    label(ctx, `wall${i}`, cx + 14 * nx, cy + 14 * ny, 12, lit || "#fff", null);
  });
}

function drawObject(ctx, view, o, n, lit) {
  const c = corners(o);
  const door = o.category === "door";
  path(ctx, view, c);
  ctx.fillStyle = door ? "rgba(150,90,30,0.12)" : "rgba(40,70,160,0.18)";
  ctx.fill();
  ctx.strokeStyle = lit || (door ? "#96581e" : "#284aa0");
  ctx.lineWidth = lit ? 4 : 1.5;
  ctx.stroke();
  if (door) drawSwing(ctx, view, c, o);
  const [cx, cy] = view.px(o.position[0], o.position[1]);
  const h = (o.heading * Math.PI) / 180;
  const [tx, ty] = view.px(o.position[0] + (o.size[1] / 2) * Math.sin(h), o.position[1] + (o.size[1] / 2) * Math.cos(h));
  arrow(ctx, cx, cy, tx, ty, "#c81e1e");
  const size = Math.max(9, Math.min(13, (Math.min(o.size[0], o.size[1]) * view.scale) / 3));
  label(ctx, door ? `obj${n} door` : o.category, cx, cy - size * 0.7, size, lit || "#1b2a55");
  if (!door) label(ctx, `obj${n}`, cx, cy + size * 0.7, size - 1, lit || "#555");
}

// A door's footprint is its swing clearance: the leaf hinges at a back
// corner (the wall side) and sweeps a quarter circle into the room.
function drawSwing(ctx, view, c, o) {
  const [hx, hy] = view.px(c[0][0], c[0][1]);
  const [fx, fy] = view.px(c[3][0], c[3][1]);
  const [bx, by] = view.px(c[1][0], c[1][1]);
  const r = Math.min(o.size[0], o.size[1]) * view.scale;
  ctx.strokeStyle = "#96581e";
  ctx.lineWidth = 2;
  ctx.beginPath();
  ctx.moveTo(hx, hy);
  const lf = Math.hypot(fx - hx, fy - hy) || 1;
  ctx.lineTo(hx + ((fx - hx) / lf) * r, hy + ((fy - hy) / lf) * r);
  ctx.stroke();
  const a0 = Math.atan2(by - hy, bx - hx);
  const a1 = Math.atan2(fy - hy, fx - hx);
  let sweep = a1 - a0;
  while (sweep > Math.PI) sweep -= 2 * Math.PI;
  while (sweep < -Math.PI) sweep += 2 * Math.PI;
  ctx.setLineDash([4, 3]);
  ctx.beginPath();
  ctx.arc(hx, hy, r, a0, a1, sweep < 0);
  ctx.stroke();
  ctx.setLineDash([]);
}

function arrow(ctx, x0, y0, x1, y1, colour) {
  ctx.strokeStyle = colour;
  ctx.fillStyle = colour;
  ctx.lineWidth = 2;
  ctx.beginPath();
  ctx.moveTo(x0, y0);
  ctx.lineTo(x1, y1);
  ctx.stroke();
  const a = Math.atan2(y1 - y0, x1 - x0);
  ctx.beginPath();
  ctx.moveTo(x1, y1);
  ctx.lineTo(x1 - 7 * Math.cos(a - 0.45), y1 - 7 * Math.sin(a - 0.45));
  ctx.lineTo(x1 - 7 * Math.cos(a + 0.45), y1 - 7 * Math.sin(a + 0.45));
  ctx.closePath();
  ctx.fill();
}

function drawScale(ctx, view) {
  const y = ctx.canvas.height - 16;
  const x = 16;
  ctx.strokeStyle = "#fff";
  ctx.lineWidth = 3;
  ctx.beginPath();
  ctx.moveTo(x, y);
  ctx.lineTo(x + view.scale, y);
  ctx.stroke();
  label(ctx, "1 m", x + view.scale / 2, y - 10, 12, "#fff", null);
  label(ctx, "N \u2191", ctx.canvas.width - 24, 16, 14, "#fff", null);
}

/**
 * A [4, H, W] mask (Uint8Array, C order) as a tint, for the orientations
 * `shown` (booleans); returns how many cells were painted.
 */
export function drawMask(ctx, view, grid, mask, shown, alpha = 0.4) {
  ctx.clearRect(0, 0, ctx.canvas.width, ctx.canvas.height);
  if (!mask) return 0;
  const { width: w, height: h, resolution: r } = grid;
  const side = r * view.scale;
  let painted = 0;
  for (let k = 0; k < 4; k++) {
    if (!shown[k]) continue;
    const [cr, cg, cb] = ORIENTATION_RGB[k];
    ctx.fillStyle = `rgba(${cr},${cg},${cb},${alpha})`;
    for (let i = 0; i < h; i++) {
      for (let j = 0; j < w; j++) {
        if (!mask[(k * h + i) * w + j]) continue;
        const [x, y] = view.px(grid.xmin + j * r, grid.ymin + (i + 1) * r);
        ctx.fillRect(x, y, side + 0.5, side + 0.5);
        painted++;
      }
    }
  }
  return painted;
}

/** The query's footprint at a cell with orientation k, following the pointer. */
export function drawFootprint(ctx, view, grid, cell, k, size, ok) {
  ctx.clearRect(0, 0, ctx.canvas.width, ctx.canvas.height);
  if (!cell) return;
  const [i, j] = cell;
  const o = {
    position: [grid.xmin + (j + 0.5) * grid.resolution, grid.ymin + (i + 0.5) * grid.resolution],
    heading: 90 * k,
    size,
  };
  path(ctx, view, corners(o));
  ctx.fillStyle = ok ? "rgba(30,160,60,0.25)" : "rgba(200,30,30,0.2)";
  ctx.fill();
  ctx.strokeStyle = ok ? "#1e9e3c" : "#c81e1e";
  ctx.lineWidth = 2;
  ctx.stroke();
  const [cx, cy] = view.px(o.position[0], o.position[1]);
  const h = (o.heading * Math.PI) / 180;
  const [tx, ty] = view.px(o.position[0] + (size[1] / 2) * Math.sin(h), o.position[1] + (size[1] / 2) * Math.cos(h));
  arrow(ctx, cx, cy, tx, ty, ok ? "#1e9e3c" : "#c81e1e");
}

/** The rectangle being dragged, outlined. */
export function drawDrag(ctx, view, grid, a, b, erase) {
  const [i0, i1] = [Math.min(a[0], b[0]), Math.max(a[0], b[0])];
  const [j0, j1] = [Math.min(a[1], b[1]), Math.max(a[1], b[1])];
  const r = grid.resolution;
  const [x0, y0] = view.px(grid.xmin + j0 * r, grid.ymin + (i1 + 1) * r);
  const [x1, y1] = view.px(grid.xmin + (j1 + 1) * r, grid.ymin + i0 * r);
  ctx.strokeStyle = erase ? "#c81e1e" : "#111";
  ctx.setLineDash([5, 4]);
  ctx.lineWidth = 2;
  ctx.strokeRect(x0, y0, x1 - x0, y1 - y0);
  ctx.setLineDash([]);
}
