"""A rerun of the example videos keeps what was rendered from the same inputs, and only that
(experiments.video_record, used by experiments.videos.render_examples)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from experiments import videos
from experiments.runner import FitSpec, TrialSpec
from experiments.video_record import record_path

TASK = "flower_in_vase"


def _examples() -> tuple[list[TrialSpec], list[dict]]:
    """Two methods' trials on three situations: each method has a success and a failure."""
    fit = FitSpec(TASK, "fwmg", ("a.npz", "b.npz"), 0)
    specs, rows = [], []
    for m in ("fwmg", "tpgmm"):
        for i in range(3):
            specs.append(TrialSpec(TASK, m, "random20", i, 0, fit))
            ok = i != 1
            rows.append(
                {**specs[-1].base_row(), "success": ok, "reason": None if ok else "grasp_failed"}
            )
    return specs, rows


@pytest.fixture
def renders(monkeypatch: pytest.MonkeyPatch) -> list[str]:
    """The names of the videos rendered (a fake renderer writes the MP4 and two key frames)."""
    import imageio.v2 as imageio

    rendered: list[str] = []

    def fake_render(spec: TrialSpec, path: str, row: dict | None = None) -> videos.RenderedTrial:
        rendered.append(Path(path).name)
        Path(path).write_bytes(b"mp4")
        frames = []
        for k in range(2):
            png = Path(path).with_name(f"{Path(path).stem}_{k}_front.png")
            imageio.imwrite(png, np.full((24, 32, 3), 60 * k + 20 * spec.situation, np.uint8))
            frames.append(str(png))
        ok = row is not None and bool(row["success"])
        return videos.RenderedTrial(path, frames, ok, None if ok else "grasp_failed")

    monkeypatch.setattr(videos, "render_spec", fake_render)
    return rendered


def test_a_rerun_renders_nothing_and_returns_the_same_files(
    tmp_path: Path, renders: list[str]
) -> None:
    specs, rows = _examples()
    first = videos.render_examples(tmp_path, rows, specs)
    assert len(renders) == 4  # a success and a failure per method
    sheet = tmp_path / videos.contact_sheet_name(TASK)
    sheet.unlink()
    renders.clear()
    again = videos.render_examples(tmp_path, rows, specs)
    assert renders == []
    assert again == first
    assert sheet.is_file()  # the contact sheet is drawn again from the kept key frames
    record = json.loads(record_path(first[0]).read_text())
    assert record["video"] == first[0].name  # relative: the folder may move
    assert len(record["key_frames"]) == 2 and record["success"] is True


def test_only_the_video_whose_inputs_changed_is_rendered_again(
    tmp_path: Path, renders: list[str]
) -> None:
    specs, rows = _examples()
    videos.render_examples(tmp_path, rows, specs)
    renders.clear()
    # The fwmg failure's row is another one now (its plan choice differs): that video only.
    changed = [
        {**r, "plans_checked": 2} if (r["method"], r["situation"]) == ("fwmg", 1) else r
        for r in rows
    ]
    videos.render_examples(tmp_path, changed, specs)
    assert renders == [f"{TASK}_fwmg_failure_random20001.mp4"]


def test_another_code_revision_renders_every_video_again(
    tmp_path: Path, renders: list[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    specs, rows = _examples()
    videos.render_examples(tmp_path, rows, specs)
    renders.clear()
    monkeypatch.setattr("experiments.video_record.code_revision", lambda: "0" * 12)
    videos.render_examples(tmp_path, rows, specs)
    assert len(renders) == 4


@pytest.mark.parametrize("damage", ["no record", "torn record", "key frame gone", "video gone"])
def test_a_video_whose_record_or_files_are_incomplete_is_rendered_again(
    tmp_path: Path, renders: list[str], damage: str
) -> None:
    specs, rows = _examples()
    files = videos.render_examples(tmp_path, rows, specs)
    video = files[0]
    record = record_path(video)
    if damage == "no record":  # interrupted after the video, before its record
        record.unlink()
    elif damage == "torn record":
        record.write_text(record.read_text()[:20])
    elif damage == "key frame gone":
        Path(tmp_path / "videos" / json.loads(record.read_text())["key_frames"][1]).unlink()
    else:
        video.unlink()
    renders.clear()
    videos.render_examples(tmp_path, rows, specs)
    assert renders == [video.name]
    assert json.loads(record.read_text())["video"] == video.name


def test_a_render_that_fails_leaves_no_record_and_is_tried_again(
    tmp_path: Path, renders: list[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    specs, rows = _examples()
    files = videos.render_examples(tmp_path, rows, specs)
    changed = [{**r, "plans_checked": 5} for r in rows]  # every video's inputs change

    def broken(spec: TrialSpec, path: str, row: dict | None = None) -> videos.RenderedTrial:
        raise RuntimeError("no GL context")

    monkeypatch.setattr(videos, "render_spec", broken)
    assert [f for f in videos.render_examples(tmp_path, changed, specs) if f.suffix == ".mp4"] == []
    # The old videos, their key frames and records are gone: nothing of the old inputs is
    # taken for the new ones, nor linked from the summary.
    assert not any(f.exists() or record_path(f).exists() for f in files if f.suffix == ".mp4")
    assert list((tmp_path / "videos").glob("*.png")) == []
