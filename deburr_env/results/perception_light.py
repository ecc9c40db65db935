"""Tables of the segmenter's figures in any light: its edge refiner's boxes and the fresh images of every light
level (``scripts/compare_refiner_boxes.py``, ``deburr-figures light``)."""

from __future__ import annotations

from deburr_env.text import markdown_text

__all__ = ["light_table", "refiner_boxes_table"]


def refiner_boxes_table(record: dict) -> str:
    """The edge refiner's two boxes on test splits (``scripts/compare_refiner_boxes.py``): a line per dataset and
    lighting level, then per dataset the masks that differ and the median times."""
    lines = ["| data | light | mean IoU tight / fixed [%] | lowest IoU tight / fixed [%] |", "|---|---|---|---|"]
    for r in record["rows"]:
        for lv in r["mean_iou_pct"]["tight"]:
            lines.append(f"| {markdown_text(r['data'])} | {lv} | {r['mean_iou_pct']['tight'][lv]:.3f} / "
                         f"{r['mean_iou_pct']['fixed'][lv]:.3f} | {r['min_iou_pct']['tight'][lv]:.2f} / "
                         f"{r['min_iou_pct']['fixed'][lv]:.2f} |")
    lines.append("")
    lines += [f"- {markdown_text(r['data'])}: {r['images_differing']} of {r['images']} masks differ, by at most "
              f"{r['pixels_differing_max']} px; median segmentation {r['ms_median']['tight']:.0f} ms (tight), "
              f"{r['ms_median']['fixed']:.0f} ms (fixed)" for r in record["rows"]]
    return "\n".join(lines)


def light_table(record: dict) -> str:
    """``deburr-figures light``: per image set and light level, the colour mask's and the fitted rings' mean and lowest
    IoU and the share of images at IoU >= 99 %; then each set's worst images."""
    lines = ["| images | light | n | mean IoU [%] segmenter / rings fitted | IoU ≥ 99 % | lowest IoU [%] |",
             "|---|---|---|---|---|---|"]
    for name, rows in record["sets"].items():
        for lv in sorted({r["light"] for r in rows}) + ["all"]:
            sel = [r for r in rows if lv in ("all", r["light"])]
            seg = [r["iou_segmenter"] for r in sel]
            fit = [r["iou_rings"] for r in sel]
            lines.append(f"| {markdown_text(name)} | {lv} | {len(sel)} | {100 * sum(seg) / len(sel):.2f} / "
                         f"{100 * sum(fit) / len(sel):.2f} | {sum(v >= 0.99 for v in seg) / len(sel):.0%} / "
                         f"{sum(v >= 0.99 for v in fit) / len(sel):.0%} | {100 * min(seg):.2f} / "
                         f"{100 * min(fit):.2f} |")
    lines.append("")
    for name, rows in record["sets"].items():
        worst = sorted(rows, key=lambda r: r["iou_rings"])[:3]
        lines.append(f"- {markdown_text(name)}, worst with the rings fitted: " + ", ".join(
            f"seed {r['seed']} ({r['light']}) {100 * r['iou_rings']:.2f} %" for r in worst))
    return "\n".join(lines)
