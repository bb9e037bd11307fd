"""Stage build_buffer@<variant>: latent parameters of every window, and Figures 4 and 5.

``buffer.pt`` holds the training motions' windows (what the policies learn from);
``unseen.pt`` the windows of the motions only evaluated, encoded by the same encoder.
"""

from __future__ import annotations

from pathlib import Path

from bmi.config import BuildBufferConfig, load_section, to_dict
from bmi.data.prepared_dataset import PreparedDataset
from bmi.io import atomic_dir, sha256, write_json, write_yaml
from bmi.latent.buffer import build_buffer
from bmi.latent.checkpoint import load_latent_model
from bmi.latent.plots import latent_manifold, phase_circles
from bmi.latent.windows import gather_groups
from bmi.stage import parser, run


def main(argv: list[str] | None = None) -> None:
    p = parser(__doc__)
    p.add_argument("--model", required=True, type=Path, help="latent model checkpoint")
    p.add_argument("--prepared", required=True, type=Path, help="the training motions")
    p.add_argument("--unseen", required=True, type=Path, help="the motions only evaluated")
    p.add_argument("--out", required=True, type=Path, help="output folder")
    args = p.parse_args(argv)
    cfg = load_section(BuildBufferConfig, args.params, "build_buffer")
    ckpt = load_latent_model(args.model)
    data = PreparedDataset.load(args.prepared)
    digest = sha256(args.model)
    buffer = build_buffer(ckpt.model, data, cfg.stride, cfg.batch_size, digest)
    unseen = build_buffer(ckpt.model, PreparedDataset.load(args.unseen), cfg.stride,
                          cfg.batch_size, digest)
    windows = gather_groups(data.normalized_latent(), buffer.start_frame, ckpt.model.window)
    with atomic_dir(args.out) as tmp:
        buffer.save(tmp / "buffer.pt")
        unseen.save(tmp / "unseen.pt")
        stats = {k: v.tolist() for k, v in buffer.stats().items()}
        write_json(tmp / "stats.json", {"windows": len(buffer.motion_id), "variant": ckpt.variant,
                                        "theta_order": "frequency, amplitude, offset", **stats})
        phase_circles(buffer, list(cfg.phase_figure_motions), tmp / "phase_circles.png",
                      f"Learned latent phases ({ckpt.variant})")
        latent_manifold(buffer, windows.flatten(1).numpy(), tmp / "latent_manifold.png",
                        f"Latent manifolds of {len(buffer.motion_names)} motions "
                        f"({ckpt.variant})")
        write_yaml(tmp / "params.yaml", {"build_buffer": to_dict(cfg)})
    print(f"[{ckpt.variant}] {len(buffer.motion_id)} windows, {len(unseen.motion_id)} of "
          f"unseen motions -> {args.out}")


if __name__ == "__main__":
    run(main)
