"""Markdown tables of the stored rows: one function per kind of result file, used by the command that
measures it (what it prints) and by the results pages (what ``docs/results/`` shows).

Every function takes the data as the command wrote it (the parsed JSON) and returns a Markdown table;
none reads a file or measures anything, so the printed table and the page's are the same text.
"""

from __future__ import annotations

import numpy as np

__all__ = ["THESIS_PERCEPTION", "env_table", "lfd_sets_table", "lfd_table",
           "matching_table", "memory_table", "noise_table", "paths_paired_table", "paths_table", "perception_tables",
           "reclamp_tables", "record_tables", "reset_timing_table", "summary_table",
           "task_noise_table", "task_probe_table", "task_rank_table", "task_search_table"]

#: The thesis' segmentation figures (Mask R-CNN X101-FPN on real photos; ch. 3), beside ours.
THESIS_PERCEPTION = {
    "ap": {"0.95": 100.0, "0.975": 97.8, "0.99": 77.5},
    "iou": {
        "learned": {"standard": 96.69, "brighter": 96.10, "darker": 96.65},
        "global_threshold": {"standard": 97.86, "brighter": 2.90, "darker": 30.35},
        "otsu": {"standard": 94.82, "brighter": 94.94, "darker": 92.99},
    },
}
_LEVELS = ("standard", "brighter", "darker")


def perception_tables(scores: dict) -> str:
    """``deburr-figures perception --out``'s scores: COCO mask AP, mean IoU per lighting level, reconstruction."""
    ap = scores["ap"]
    lines = [f"test split; global threshold tuned on standard train images: {scores['global_threshold']:.0f}; "
             f"learned segmenter {scores['learned_ms_median']:.0f} ms a frame (median)", "",
             "| COCO mask AP | IoU 0.95 | IoU 0.975 | IoU 0.99 |", "|---|---|---|---|",
             "| thesis (X101-FPN, real photos) | " + " | ".join(f"{THESIS_PERCEPTION['ap'][k]:.1f}" for k in ap) + " |",
             "| ours (learned, simulated test split) | " + " | ".join(f"{ap[k]:.1f}" for k in ap) + " |", "",
             f"side (left/right) accuracy: {100 * scores['side_accuracy']:.1f} %", "",
             "| mean IoU % | standard | brighter | darker |", "|---|---|---|---|"]
    for name, ours in scores["mean_iou"].items():
        if name in THESIS_PERCEPTION["iou"]:
            th = THESIS_PERCEPTION["iou"][name]
            lines.append(f"| {name}, thesis | " + " | ".join(f"{th[lv]:.2f}" for lv in _LEVELS) + " |")
        lines.append(f"| {name}, ours | " + " | ".join(f"{ours.get(lv, float('nan')):.2f}" for lv in _LEVELS) + " |")
    rec_a, rec_b = scores["reconstruction_synthetic"], scores["reconstruction_segmenter"]
    lines += ["", "| reconstruction IoU % | (a) synthetic occlusions | (b) learned segmenter, clamped soles |",
              "|---|---|---|"]
    lines += [f"| {k} | {100 * rec_a[k]:.2f} | {100 * rec_b[k]:.2f} |" for k in rec_a]
    return "\n".join(lines)


def matching_table(summary: dict) -> str:
    """``deburr-figures matching``'s summary (``masks/method/template`` -> figures): one row each."""
    head = ("| masks | method | template | POA init → fit | POA ≥ 99.5 % (true pose) "
            "| contour err mean / p95 / max [mm] "
            "| recall > 3 mm / all | precision | area err [mm², rel] | time median / p95 [ms] |")
    lines = [head, "|" + "---|" * 10]
    for key, s in summary.items():
        masks, method, template = key.split("/")
        lines.append(
            f"| {masks} | {method} | {template} | {100 * s['poa_init_mean']:.2f} → {100 * s['poa_mean']:.2f} % "
            f"| {100 * s['poa_ge_995']:.1f} % ({100 * s['poa_true_pose_ge_995']:.1f} %) "
            f"| {s['contour_err_mean_mm']:.3f} / {s['contour_err_p95_mm']:.3f} / "
            f"{s['contour_err_max_mm']:.2f} | {100 * s['recall_wide']:.1f} / {100 * s['recall_all']:.1f} % "
            f"| {100 * s['precision']:.1f} % | {s['area_err_mean_abs_mm2']:.2f}, {100 * s['area_err_rel']:.1f} % "
            f"| {s['time_median_ms']:.1f} / {s['time_p95_ms']:.1f} |")
    return "\n".join(lines)


def paths_table(rows: list[dict]) -> str:
    """``deburr-figures paths``' episode rows: refusals, losses, failures, re-plans and retimes per mode."""
    lines = ["| mode | episodes | refused | tracking losses (> 2 mm in cuts) | largest error in cuts / anywhere [mm] "
             "| collisions | other failures | re-planned | slowed down | removed burr mean | reset median / p95 [ms] |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for mode in ("oracle", "pipeline"):
        mine = [r for r in rows if r["mode"] == mode]
        ran = [r for r in mine if not r["refused"]]
        if not ran:
            continue
        reset = np.array([r["reset_ms"] for r in ran])
        lines.append(
            f"| {mode} | {len(mine)} | {len(mine) - len(ran)} | "
            f"{sum(r['tracking_error_max_mm'] > 2.0 for r in ran)} | "
            f"{max(r['tracking_error_max_mm'] for r in ran):.2f} / "
            f"{max(r['tracking_error_all_max_mm'] for r in ran):.2f} | "
            f"{sum(r['failure'] == 'collision' for r in ran)} | "
            f"{sum(bool(r['failure']) and r['failure'] != 'collision' for r in ran)} | "
            f"{sum(r['path_replans'] > 0 for r in ran)} | {sum(r['path_retimes'] > 0 for r in ran)} | "
            f"{100 * np.mean([r['removed_burr_fraction'] for r in ran]):.1f} % | "
            f"{np.median(reset):.0f} / {np.percentile(reset, 95):.0f} |")
    return "\n".join(lines)


def paths_paired_table(rows: list[dict], baseline: list[dict]) -> str:
    """``deburr-figures paths``: paired differences (``rows`` - ``baseline``) on the episodes both ran."""
    from deburr_env.benchmark.compare import paired_difference
    from deburr_env.planning.clockwise import PlannerConfig

    dt = PlannerConfig().dt  # the episodes run the default env

    before = {(r["mode"], r["seed"]): r for r in baseline if not r.get("refused")}
    lines = ["| mode | figure | episodes | mean ± 95 % | median | wins / losses | signed-rank p |",
             "|---|---|---|---|---|---|---|"]
    for mode in ("oracle", "pipeline"):
        pairs = [(r, before[(mode, r["seed"])]) for r in rows
                 if r["mode"] == mode and not r["refused"] and (mode, r["seed"]) in before]
        if not pairs:
            continue
        for figure, value in (("removed burr [points]", lambda r: 100.0 * r["removed_burr_fraction"]),
                              ("cycle time [s]", lambda r: r["path_steps"] * dt)):
            d = paired_difference([value(a) for a, _ in pairs], [value(b) for _, b in pairs])
            lines.append(f"| {mode} | {figure} | {len(pairs)} | {d['mean']:+.3f} ± {d['ci95']:.3f} | "
                         f"{d['median']:+.3f} | {d['wins']} / {d['losses']} | {d['p_signed_rank']:.3g} |")
    return "\n".join(lines)


def env_table(record: dict) -> str:
    """``deburr-figures env --out``'s record: zero-residual episodes per perception mode, and the throughput."""
    results = record["modes"]
    head = ("| mode | episodes | removed burr mean / min | episodes ≥ 95 % | clamp-free burrs removed "
            "| gouge mean / max [mm²] "
            "| path error mean / max [mm] | tracking mean / max [mm] | reset median / p95 [ms] | failures |")
    lines = [head, "|" + "---|" * 10]
    for mode, rows in results.items():
        rem = np.array([r["removed_burr_fraction"] for r in rows])
        gouge = np.array([r["gouge_mm2"] for r in rows])
        pe = np.array([r["path_error_mm"] for r in rows])
        pemax = np.array([r["path_error_max_mm"] for r in rows])
        tr = np.array([r["tracking_error_mm"] for r in rows])
        trmax = np.array([r["tracking_error_max_mm"] for r in rows])
        reset = np.array([r["reset_ms"] for r in rows])
        fails = sum(bool(r["failure"]) for r in rows)
        free = sum(r["removed_clamp_free_fraction"] * r["clamp_free_burr_mm2"] for r in rows) / max(
            sum(r["clamp_free_burr_mm2"] for r in rows), 1e-9)
        lines.append(
            f"| {mode} | {len(rows)} | {100 * rem.mean():.1f} / {100 * rem.min():.1f} % | "
            f"{100 * np.mean(rem >= 0.95):.0f} % | {100 * free:.1f} % | {gouge.mean():.2f} / {gouge.max():.2f} | "
            f"{pe.mean():.3f} / {pemax.max():.3f} | {tr.mean():.3f} / {trmax.max():.2f} | "
            f"{np.median(reset):.0f} / {np.percentile(reset, 95):.0f} | {fails} |")
    steps = record.get("throughput_steps_s")
    if steps:
        ours, pusher = steps["SoleDeburr-v0"], steps["Pusher-v5"]
        lines += ["", f"throughput (oracle, no render, 1 process, resets included): SoleDeburr-v0 {ours:.0f} "
                      f"steps/s, Pusher-v5 {pusher:.0f} steps/s in the same run, ratio {ours / pusher:.3f}"]
        if "physics_only" in steps:
            bound, task = steps["physics_only"], steps["SoleDeburrCellSevere-v3 control steps"]
            lines += [f"against the physics alone (the same substeps, nothing else: {bound:.0f} steps/s): "
                      f"SoleDeburr-v0 {ours / bound:.2f}, SoleDeburrCellSevere-v3 (force-control underneath, "
                      f"{task:.0f} control steps/s) {task / bound:.2f}"]
    return "\n".join(lines)


def _mean(rows, key, scale=1.0) -> str:
    x = np.array([r[key] for r in rows if key in r], dtype=float)
    return f"{scale * x.mean():.2f}" if len(x) else "–"


def reclamp_tables(record: dict) -> str:
    """``deburr-figures reclamp --out``'s record: per pass, and each look's perception against the truth."""
    results = record["modes"]
    lines = ["| mode | episodes | second passes | removed, all burr [%] | removed in pass 1 [%] "
             "| clamp-free removed [%] | gouge pass 1 / 2 [mm²] | steps pass 1 / 2 | reset [s] "
             "| second look and plan [s] "
             "| burr left under the first clamps [mm²] | under the new ones [mm²] (episodes) | shift [mm] | failures |",
             "|" + "---|" * 14]
    for mode, rows in results.items():
        two = [r for r in rows if r["passes"] > 1]
        burr = np.array([r["burr_mm2"] for r in rows])
        p1 = np.array([r["removed_pass1_mm2"] for r in rows])
        lines.append(
            f"| {mode} | {len(rows)} | {len(two)} | {_mean(rows, 'removed_burr_fraction', 100)} | "
            f"{100 * np.mean(np.where(burr > 0, p1 / np.maximum(burr, 1e-9), 1.0)):.2f} | "
            f"{_mean(rows, 'removed_clamp_free_fraction', 100)} | {_mean(rows, 'gouge_pass1_mm2')} / "
            f"{_mean(rows, 'gouge_pass2_mm2')} | {_mean(rows, 'steps_pass1')} / {_mean(two, 'steps_pass2')} | "
            f"{_mean(rows, 'reset_seconds')} | {_mean(two, 'reclamp_seconds')} | "
            f"{_mean(two, 'burr_left_under_clamps_mm2')} | {_mean(two, 'burr_under_new_clamps_mm2')} "
            f"({sum(r['burr_under_new_clamps_mm2'] > 0 for r in two)}) | "
            f"{_mean(two, 'reclamp_shift_mm')} | {sum(bool(r['failure']) for r in rows)} |")
    scored = {m: rows for m, rows in results.items() if m != "oracle"}
    if scored:
        lines += ["", "| mode | view | episodes | sole IoU mean / min | reconstructed IoU mean / min "
                      "| POA mean / min [%] | burr recall [%] | burr precision [%] |", "|" + "---|" * 8]
        for mode, rows in scored.items():
            for i in (1, 2):
                mine = [r for r in rows if f"poa_pass{i}" in r]
                if not mine:
                    continue
                iou = np.array([r[f"sole_iou_pass{i}"] for r in mine])
                rec = np.array([r[f"reconstructed_iou_pass{i}"] for r in mine])
                poa = np.array([r[f"poa_pass{i}"] for r in mine])
                hit = sum(r[f"burr_hit_px_pass{i}"] for r in mine)
                true = sum(r[f"burr_true_px_pass{i}"] for r in mine)
                det = sum(r[f"burr_detected_px_pass{i}"] for r in mine)
                lines.append(f"| {mode} | {'first look' if i == 1 else 'second look'} | {len(mine)} | "
                             f"{iou.mean():.4f} / {iou.min():.4f} | {rec.mean():.4f} / {rec.min():.4f} | "
                             f"{100 * poa.mean():.2f} / {100 * poa.min():.2f} | {100 * hit / max(true, 1):.1f} | "
                             f"{100 * hit / max(det, 1):.1f} |")
    return "\n".join(lines)


def noise_table(summary: list[dict]) -> str:
    """``deburr-figures noise``' summary: removal and gouge under each residual, beside a zero residual."""
    lines = ["| residual | axis | clamp-free removed | Δ to zero (95 % CI) [points] | removed | gouge [mm²] "
             "| tracking mean / max [mm] | failures |", "|---|---|---|---|---|---|---|---|"]
    for s in summary:
        axis = ("tangent", "normal", "z")[s["axis"]] if s["axis"] >= 0 else "all"
        label = "zero" if s["kind"] == "zero" else f"{s['kind']} {s['amp_deg']:g}°"
        lines.append(f"| {label} | {axis} | {s['clamp_free_pct']:.1f} % | {s['diff_pct']:+.1f} ± {s['ci_pct']:.1f} "
                     f"| {s['removed_pct']:.1f} % | {s['gouge_mm2']:.2f} | {s['tracking_mm']:.3f} / "
                     f"{s['tracking_max_mm']:.2f} | {s['failures']} |")
    return "\n".join(lines)


def lfd_table(results: dict, thesis_add_s: float | None = None) -> str:
    """``deburr-lfd eval --json``'s results: ADD-S and ADD accuracy and median errors per set of frames."""
    lines = ["| set | frames | ADD-S | ADD | ADD-S median [mm] | rotation median [deg] | translation median [mm] "
             "| flagged | failures unflagged |", "|---|---|---|---|---|---|---|---|---|"]
    if thesis_add_s is not None:
        lines.append(f"| thesis (EfficientPose, its test frames) | | {100 * thesis_add_s:.2f} % | | | | | | |")
    for name, s in results.items():
        lines.append(f"| {name} | {s['n']} | {100 * s['add_s_accuracy']:.2f} % | {100 * s['add_accuracy']:.2f} % | "
                     f"{s['add_s_median_mm']:.2f} | {s['rotation_median_deg']:.2f} | "
                     f"{s['translation_median_mm']:.2f} | {s['flagged']} | {s['failures_unflagged']} |")
    return "\n".join(lines)


def lfd_sets_table(record: dict) -> str:
    """T′ learned from sets of videos (``deburr-lfd learn --out``, one entry a set): its error to the expert's
    own T′, per video, with RGB-D poses, what was demonstrated, the spread, and the frames each video kept."""
    lines = ["| videos (seeds) | T′ to the expert's [deg] | per video [deg] | with RGB-D poses [deg] "
             "| demonstrated to the expert's [deg] | spread median / p90 [deg] "
             "| frames kept (flagged; tool in view) of the total | date |", "|---|---|---|---|---|---|---|---|"]
    for s in record["sets"]:
        per_video = ", ".join(f"{v:.1f}" for v in s["per_video_error_to_expert_deg"])
        rgbd = s.get("rgbd_pose_error_to_expert_deg")
        frames = ", ".join(f"{u} ({f}; {v}) of {n}" for u, f, v, n in zip(s["frames_used"], s["frames_flagged"],
                                                                          s["frames_tool_in_view"], s["frames_total"]))
        lines.append(f"| {s['seeds'][0]}–{s['seeds'][-1]} | {s['error_to_expert_deg']:.2f} | {per_video} | "
                     f"{'–' if rgbd is None else f'{rgbd:.2f}'} | {s['demonstrated_to_expert_deg']:.2f} | "
                     f"{s['spread_deg']:.1f} / {s['spread_p90_deg']:.1f} | {frames} | {s.get('date', '–')} |")
    return "\n".join(lines)


def summary_table(summary: dict) -> str:
    """A summary of ``deburr-figures export`` or ``photo``: one figure a row (where it came from left out)."""
    from deburr_env.results.record import PROVENANCE_KEYS

    lines = ["| figure | value |", "|---|---|"]
    for k, v in summary.items():
        if k in PROVENANCE_KEYS:
            continue
        lines.append(f"| {k} | {v:.4g} |" if isinstance(v, float) else f"| {k} | {v} |")
    return "\n".join(lines)


def reset_timing_table(record: dict) -> str:
    """Reset and segmenter medians, the new code beside the old, round by round (``deburr-figures look``)."""
    looks = list(record["rounds"][0]["reset_median_ms"]["new"])
    lines = ["| round | " + " | ".join(f"reset median: {k}" for k in looks)
             + " | segmenter median: plain / workshop |", "|---|" + "---|" * (len(looks) + 1)]
    for i, r in enumerate(record["rounds"], 1):
        reset, seg = r["reset_median_ms"], r["segmenter_median_ms"]
        cells = [f"{reset['old'][k]:.0f} → {reset['new'][k]:.0f} ms" if k in reset["old"]
                 else f"{reset['new'][k]:.0f} ms" for k in looks]
        segs = (f"{seg['old']['plain']:.0f} / {seg['old']['workshop']:.0f} → "
                f"{seg['new']['plain']:.0f} / {seg['new']['workshop']:.0f} ms")
        lines.append(f"| {i}, {r['old_commit']} → {r['new_commit']} | " + " | ".join(cells) + f" | {segs} |")
    return "\n".join(lines)


def memory_table(record: dict) -> str:
    """Resident memory over resets (``deburr-figures env --memory-resets N``), a row per box of the edge refiner."""
    lines = ["| refiner's box | resets | after warm-up | at the end | growth after warm-up |", "|---|---|---|---|---|"]
    for run in record.get("runs", [record]):  # a record of one run (before the boxes): its own row
        rss = {int(k): v for k, v in run["rss_mib"].items()}
        warm, last = run["warm_up"], max(rss)
        lines.append(f"| {run.get('refiner_box', 'tight')} | {run['resets']} | {rss[warm]:.1f} MiB (reset {warm}) | "
                     f"{rss[last]:.1f} MiB (reset {last}) | {run['growth_after_warm_up_mib']:.1f} MiB |")
    return "\n".join(lines)


def _ci(d: dict, scale: float = 1.0, digits: int = 3) -> str:
    return f"{scale * d['mean']:+.{digits}f} ± {scale * d['ci95']:.{digits}f}"


def task_rank_table(checks: dict) -> str:
    """``deburr-figures task --rank``: the known policies' returns and scores, paired returns, and how the
    return ranks with the net removed area (Spearman)."""
    lines = ["| env | policy | return | removed [mm²] | gouge [mm²] | net [mm²] | failures |",
             "|---|---|---|---|---|---|---|"]
    # One entry an env, and one a fixed cell ("rank_cellN", labelled "ENV, cell N").
    ranked = {(e if k == "rank" else f"{e}, cell {k[len('rank_cell'):]}"): r for e, c in checks.items()
              if isinstance(c, dict) for k, r in c.items() if k == "rank" or k.startswith("rank_cell")}
    for env_id, r in ranked.items():
        for name, m in r["means"].items():
            lines.append(f"| {env_id} | {name} | {m['return']:.2f} | {m['removed_mm2']:.0f} | {m['gouge_mm2']:.1f} | "
                         f"{m['net_mm2']:.0f} | {m['failures']} |")
    lines += ["", "| env | paired return | episodes (from seed) | mean ± 95 % | median | above / below 0 "
                  "| signed-rank p |", "|---|---|---|---|---|---|---|"]
    for env_id, r in ranked.items():
        for name, d in r["paired_return"].items():
            lines.append(f"| {env_id} | {name} | {r['episodes']} ({r['first_seed']}) | {_ci(d, 1, 2)} | "
                         f"{d['median']:+.2f} | {d['wins']} / {d['losses']} | {d['p_signed_rank']:.2g} |")
    lines += ["", "Spearman correlation of the return with the net removed area: "
              + ", ".join(f"{e} {r['spearman_return_net']:.4f}" for e, r in ranked.items())]
    return "\n".join(lines)


def task_search_table(checks: dict) -> str:
    """``deburr-figures task --search``: the controller with and without its height search, paired."""
    lines = ["| env | episodes (from seed) | soles changed | removed, with − without [points] | gouge [mm²] "
             "| net [mm²] |", "|---|---|---|---|---|---|"]
    for e, c in checks.items():
        s = c.get("height_search") if isinstance(c, dict) else None
        if s:
            p = s["paired"]
            lines.append(f"| {e} | {s['episodes']} ({s['first_seed']}) | {s['changed']} | "
                         f"{_ci(p['removed_fraction'], 100, 1)} | {_ci(p['gouge_mm2'], 1, 2)} | "
                         f"{_ci(p['net_mm2'], 1, 1)} |")
    return "\n".join(lines)


def task_probe_table(checks: dict) -> str:
    """``deburr-figures task --probe``: R² of a ridge regression from the observation to each correction (with a
    cell column and the corrections' spread when a probe ran in a fixed cell)."""
    probes = [(e, p) for e, c in checks.items() if isinstance(c, dict) for p in c.get("probe", {}).values()]
    names = list(probes[0][1]["r2"]) if probes else []
    in_cell = any(p.get("cell") is not None for _, p in probes)
    cell_head, cell_rule = ("cell | ", "---|") if in_cell else ("", "")
    lines = [f"| env | {cell_head}episodes (fit / scored) | observation | " + " | ".join(f"R² {n}" for n in names)
             + " |", f"|---|{cell_rule}---|---|" + "---|" * len(names)]
    for e, p in probes:
        cell = (f"{'any' if p.get('cell') is None else p['cell']} | ") if in_cell else ""
        lines.append(f"| {e} | {cell}{p['fit_episodes']} / {p['test_episodes']} | {p['observation_size']} | "
                     + " | ".join(f"{p['r2'][n]:.2f}" for n in names) + " |")
    if in_cell:
        lines += ["", "Spread of the correction on the scored soles (standard deviation, action units): "
                  + "; ".join(f"{'any cell' if p.get('cell') is None else 'cell ' + str(p['cell'])}: "
                              + ", ".join(f"{n} {p['target_std'][n]:.3f}" for n in names) for _, p in probes)]
    return "\n".join(lines)


def task_noise_table(checks: dict) -> str:
    """``deburr-figures task --noise``: the return with each hyperparameter file's exploration noise on."""
    lines = ["| hyperparameters | env | noise std | gSDE | episodes | return, deterministic → exploring |",
             "|---|---|---|---|---|---|"]
    for conf, envs in checks.get("exploration_noise", {}).items():
        for e, m in envs.items():
            std = ", ".join(map(str, m["noise_std"])) if isinstance(m["noise_std"], list) else m["noise_std"]
            lines.append(f"| {conf} | {e} | {std} | {m['use_sde']} | {m['episodes']} | "
                         f"{m['return_deterministic']:.2f} → {m['return_exploring']:.2f} |")
    return "\n".join(lines)


def record_tables(record: dict) -> str:
    """The tables of a record (:func:`~deburr_env.results.record.write_record`), each under its title."""
    from deburr_env.text import one_line

    def cell(text: str) -> str:  # the record's own words, on one line, with nothing that breaks the table
        return one_line(text, 1000).replace("|", "\\|").replace("<", "&lt;")

    parts = []
    for tab in record["tables"]:
        lines = [cell(tab["title"]), ""] if tab["title"] else []
        lines += ["| " + " | ".join(map(cell, tab["columns"])) + " |", "|" + "---|" * len(tab["columns"])]
        lines += ["| " + " | ".join(map(cell, row)) + " |" for row in tab["rows"]]
        parts.append("\n".join(lines))
    return "\n\n".join(parts)
