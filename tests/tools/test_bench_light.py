"""deburr-figures light: fresh images of every light level, scored with and without the fitted rings."""

from __future__ import annotations

import json

from deburr_env.tools.bench_light import main


def test_one_fresh_sole_under_three_lights_is_scored_and_stored(tmp_path):
    out = tmp_path / "light.json"
    main(["--soles", "1", "--first-seed", "9100000", "--gallery", str(tmp_path / "g"), "--gallery-size", "2",
          "--out", str(out)])
    record = json.loads(out.read_text())
    (name, rows), = record["sets"].items()
    assert sorted(r["light"] for r in rows) == ["brighter", "darker", "standard"]
    assert all(0.95 < r["iou_segmenter"] <= 1 and 0.95 < r["iou_rings"] <= 1 for r in rows)
    assert len(list((tmp_path / "g").glob("*.jpg"))) == 2
    assert record["command"].startswith("deburr-figures light")
