"""The record beside an example video: what it was rendered from, so that a rerun reuses it.

``fwmg paper`` films its examples after the trials. Without a record, a rerun on a finished
folder renders every video again (about 95 s of a rerun that otherwise takes seconds). Each
video ``V.mp4`` gets ``V.json`` beside it, written atomically once the MP4 and its key frames
are written. It holds the identity of what the video shows and what the rendering returned:

- the code revision (:func:`experiments.revision.code_revision`): the rendering code, its
  defaults (size, frame rate, camera), the models, the versions of the packages results
  depend on and the machine's numerics. Not the video encoder or the GL backend: they change
  a video's bytes, not the trial it shows;
- the trial's key (:attr:`experiments.trial_spec.TrialSpec.key`), with the digest of the
  trial's inputs;
- the example's kind (success, failure, or a label such as the moving-target one);
- a digest of the row whose plan choice the video replays, without its timings.

A video is reused only when its record names the same identity and every file it lists
exists. Otherwise the video, its listed key frames and its record are removed, and it is
rendered again. So an interrupted render never leaves a record beside files it did not
finish, and a failed one leaves no video of other inputs for the summary to link.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple

from experiments.identity import canonical_json
from experiments.results import Row, without_timing, write_json_atomic
from experiments.revision import code_revision

if TYPE_CHECKING:
    from experiments.trial_spec import TrialSpec


class RenderedTrial(NamedTuple):
    """What :func:`experiments.videos.render_spec` wrote and how the trial ended."""

    video: str
    key_frames: list[str]
    success: bool
    reason: str | None


def record_path(video: Path) -> Path:
    """The record beside ``video``: the same name with ``.json``."""
    return video.with_suffix(".json")


def video_identity(spec: TrialSpec, kind: str, row: Row | None) -> dict[str, Any]:
    """What a video of ``spec`` filmed as ``kind``, replaying ``row``'s plan choice, shows."""
    digest = None
    if row is not None:
        digest = hashlib.sha256(canonical_json(without_timing(row)).encode()).hexdigest()
    identity = {"code_revision": code_revision(), "trial": spec.key, "kind": kind, "row": digest}
    return json.loads(canonical_json(identity))


def _name(file: str, folder: Path) -> str:
    """``file`` relative to ``folder`` when it is in it (the record survives a moved folder)."""
    p = Path(file)
    return p.name if p.parent == folder else str(p)


def write_record(video: Path, identity: dict[str, Any], rendered: RenderedTrial) -> Path:
    """Write the record of the finished ``rendered`` video at ``video``."""
    folder = video.parent
    return write_json_atomic(
        record_path(video),
        {
            "identity": identity,
            "video": _name(rendered.video, folder),
            "key_frames": [_name(f, folder) for f in rendered.key_frames],
            "success": bool(rendered.success),
            "reason": rendered.reason,
        },
    )


def kept(video: Path, identity: dict[str, Any]) -> RenderedTrial | None:
    """The rendering recorded beside ``video`` if it shows ``identity`` and all its files
    exist. Otherwise (no record, an unreadable one, another identity, a missing file) None,
    once the video, the key frames its record lists and the record are removed: a render that
    then fails leaves nothing of other inputs to be linked."""
    try:
        record = json.loads(record_path(video).read_text())
    except (OSError, ValueError):
        record = None
    rendered = _rendering(video, record, identity) if isinstance(record, dict) else None
    if rendered is None:
        listed = record.get("key_frames", []) if isinstance(record, dict) else []
        for name in listed if isinstance(listed, list) else []:
            (video.parent / str(name)).unlink(missing_ok=True)
        video.unlink(missing_ok=True)
        record_path(video).unlink(missing_ok=True)
    return rendered


def _rendering(
    video: Path, record: dict[str, Any], identity: dict[str, Any]
) -> RenderedTrial | None:
    """The rendering ``record`` describes, if it shows ``identity`` and its files exist."""
    try:
        if record["identity"] != identity:
            return None
        folder = video.parent
        files = [folder / record["video"], *(folder / f for f in record["key_frames"])]
        success, reason = bool(record["success"]), record["reason"]
    except (KeyError, TypeError):
        return None
    if not all(f.is_file() for f in files):
        return None
    return RenderedTrial(str(files[0]), [str(f) for f in files[1:]], success, reason)
