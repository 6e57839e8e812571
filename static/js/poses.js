// How a model relates to the jack's pose (GET /api/models' `poses`): the poses its
// demonstrations were taught at, whether it is task-parameterised, and whether the live
// pose lies inside the box the taught poses span.

import { h, num } from "./dom.js";

const KEYS = ["x_mm", "y_mm", "yaw_deg"];
const signed = (v) => `${v >= 0 ? "+" : "−"}${num(Math.abs(v), 1)}`;

/** The distinct taught poses (a pose taught twice counts once). */
export function distinctPoses(taught) {
  const seen = new Map();
  for (const p of taught || []) seen.set(KEYS.map((k) => num(p[k], 3)).join(","), p);
  return [...seen.values()];
}

function span(values, unit) {
  const lo = Math.min(...values);
  const hi = Math.max(...values);
  return lo === hi ? `${signed(lo)}${unit}` : `${signed(lo)}…${signed(hi)}${unit}`;
}

/** "taught at x +20.0 mm, y −15.0 mm, yaw +10.0°" or "taught at 3 poses: x −20.0…+20.0 mm, …". */
export function taughtText(poses) {
  const d = distinctPoses(poses.taught);
  if (!d.length) return "taught poses unknown";
  const ranges = `x ${span(d.map((p) => p.x_mm), " mm")}, y ${span(d.map((p) => p.y_mm), " mm")}, yaw ${span(d.map((p) => p.yaw_deg), "°")}`;
  return d.length === 1 ? `taught at ${ranges}` : `taught at ${d.length} poses: ${ranges}`;
}

/** The inside/outside badge for the live pose ("live pose inside the taught range"; `short`
 * leaves out "live pose" where a column header says it). */
export function insideBadge(poses, short = false) {
  const lead = short ? "" : "live pose ";
  return poses.live_inside
    ? h("span", { class: "pose-badge inside", dataset: { inside: "1" } }, `${lead}inside the taught range`)
    : h("span", { class: "pose-badge outside", dataset: { inside: "0" } }, `${lead}outside the taught range`);
}

/** The models table's cell: "1 pose" / "3 poses", a task-parameterised tag; the badge below. */
export function posesCell(m) {
  const p = m.poses;
  if (!p) return h("td", { class: "poses-cell" }, "–");
  const n = distinctPoses(p.taught).length;
  return h(
    "td",
    { class: "poses-cell", title: `${taughtText(p)}; the badge: where the live jack stands` },
    h("div", {}, `${n} pose${n === 1 ? "" : "s"}`,
      p.task_parameterised ? h("span", { class: "tag", title: "follows the jack's pose" }, "task-parameterised") : null),
    h("div", {}, insideBadge(p, true)),
  );
}

/** One sentence for the model's detail (and the run form). */
export function posesSentence(p) {
  const kind = p.task_parameterised
    ? "Task-parameterised: it follows the jack's pose."
    : "Plain model (base frame): it replays where it was taught.";
  const where = p.live_inside ? "The live pose lies inside the taught range." : "The live pose lies outside the taught range.";
  return `${kind} ${where}`;
}
