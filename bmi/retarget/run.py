"""The retarget stage's work: every clip of ``retarget.clips`` and ``retarget.extra_clips``,
then the validation report."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

from bmi.config import RetargetConfig
from bmi.data.convert import raw_to_full
from bmi.data.fetch import motion_filename
from bmi.errors import BmiError
from bmi.io import load_tensors
from bmi.retarget import validation
from bmi.retarget.character import REQUIRED_JOINTS, Character, load_character
from bmi.retarget.clip import load_clip
from bmi.retarget.fetch import CHARACTER_FILE, clip_filename
from bmi.retarget.plots import joint_figure
from bmi.retarget.retarget import Retargeted, retarget_clip
from bmi.robot.kinematics import joint_qpos_index, load_model


def _character(path: Path, what: str) -> Character:
    """The character file at ``path`` with every joint the retargeting reads; an error
    names the file (``what``: which params key it came from)."""
    character = load_character(path)
    missing = [name for name in REQUIRED_JOINTS if name not in character.names]
    if missing:
        raise BmiError(f"{path}: not a humanoid3d character ({what}): it lacks the joints "
                       f"{', '.join(missing)} that the retargeting reads")
    return character


def retarget_all(cfg: RetargetConfig, mocap_dir: Path, root: Path = Path(".")
                 ) -> dict[str, Retargeted]:
    """Retarget every clip of ``cfg.clips`` found in ``mocap_dir`` (with its character
    file), then each of ``cfg.extra_clips`` (paths relative to ``root``, the repository)
    with its own; ``{clip name: result}``, in that order. A missing or malformed clip or
    character is one ``BmiError`` naming the file, before anything is written."""
    out: dict[str, Retargeted] = {}
    model = load_model()
    if cfg.clips:
        character = _character(mocap_dir / CHARACTER_FILE, "fetch_mocap")
        for clip in cfg.clips:
            path = mocap_dir / clip_filename(clip)
            if not path.is_file():
                raise BmiError(f"{path}: clip {clip!r} (retarget.clips) not found")
            out[clip] = retarget_clip(cfg, load_clip(path, character), character, model)
    for extra in cfg.extra_clips:
        character = _character(root / extra.character, "retarget.extra_clips")
        path = root / extra.file
        if not path.is_file():
            raise BmiError(f"{path}: clip {extra.name!r} (retarget.extra_clips) not found")
        clip = dataclasses.replace(load_clip(path, character), name=extra.name)
        out[extra.name] = retarget_clip(cfg, clip, character, model)
    return out


def _rounded(x: object) -> object:
    if isinstance(x, dict):
        return {k: _rounded(v) for k, v in x.items()}
    if isinstance(x, float):
        return round(x, 6) if math.isfinite(x) else None
    return x


def validation_report(cfg: RetargetConfig, results: dict[str, Retargeted], dataset: Path,
                      kick_height: float, jump_height: float, figures: Path,
                      ) -> dict[str, dict]:
    """Plausibility of every clip, and the distances to FLD's motion for each clip of
    ``cfg.validate``; writes one joint figure per clip into ``figures``."""
    model = load_model()
    joints = joint_qpos_index(model)
    plaus, versus = {}, {}
    for clip, r in results.items():
        plaus[clip] = validation.plausibility(model, r, cfg.dt)
        theirs = None
        ours_stats = validation.motion_stats(model, r.motion, kick_height, jump_height)
        if clip in cfg.validate:
            path = dataset / motion_filename(cfg.validate[clip])
            fld = load_tensors(path, what="motion file")
            fld_stats = validation.motion_stats(model, fld, kick_height, jump_height)
            versus[clip] = {"fld_motion": cfg.validate[clip], "ours": ours_stats,
                            "fld": fld_stats, "distance": validation.compare(ours_stats, fld_stats)}
            theirs = raw_to_full(fld[0].float()).numpy()[:, 16:34]
        lag = joint_figure(r.qpos[1:-1][:, joints], theirs, cfg.dt,
                           round(r.period_s / cfg.dt), figures / f"{clip}.png",
                           f"{r.name}: joint angles")
        if clip in versus:
            versus[clip]["figure_lag_frames"] = lag
    summary = {clip: {"plausible": plaus[clip]["ok"],
                      "joint_mean_max_abs_diff": v["distance"]["joint_mean_max_abs_diff"],
                      "joint_mean_worst": v["distance"]["joint_mean_worst"],
                      **{f"{m}_rel": v["distance"][f"{m}_rel"]
                         for m in validation.METRICS_OF.get(v["fld_motion"], ())}}
               for clip, v in versus.items()}
    return _rounded({"plausibility": plaus, "versus_fld": versus, "summary": summary,
                     "thresholds": {"floor_p10_m": validation.FLOOR_P10,
                                    "floor_min_m": -validation.FLOOR_MIN,
                                    "stance_slide_m": validation.MAX_SLIDE,
                                    "joint_mean_rad": validation.JOINT_MEAN_TOL,
                                    "metric_rel": validation.METRIC_TOL,
                                    "kick_height_m": kick_height,
                                    "jump_height_m": jump_height},
                     "note": "distances are |ours - FLD|; *_rel are |ours - FLD| / |FLD|"}
                    )  # type: ignore[return-value]
