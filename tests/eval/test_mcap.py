"""MCAP episodes read back: summary, CRCs, Foxglove's published schemas, counts, values."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import foxglove.messages
import numpy as np
import pytest
from google.protobuf import descriptor_pb2, descriptor_pool, json_format, message_factory
from mcap.reader import make_reader

from bmi.eval.mcap_log import TOPICS, EpisodeArrays, write_episode
from bmi.robot.constants import JOINT_NAMES
from bmi.robot.kinematics import default_joint_pos, load_model


def _episode(steps: int = 7) -> EpisodeArrays:
    rng = np.random.default_rng(0)
    qpos = np.zeros((steps, 25))
    qpos[:, 2] = 0.65 + 0.01 * np.arange(steps)
    qpos[:, 3] = 1.0
    qpos[:, 7:] = default_joint_pos() + 0.01 * rng.standard_normal((steps, 18))
    latent = rng.standard_normal((steps, 4, 8))
    return EpisodeArrays(qpos=qpos, qvel=rng.standard_normal((steps, 24)),
                         torque=rng.standard_normal((steps, 18)),
                         state=rng.standard_normal((steps, 27)),
                         target=rng.standard_normal((steps, 27)),
                         action=rng.standard_normal((steps, 18)),
                         pd_target=rng.standard_normal((steps, 18)),
                         contacts=rng.random((steps, 3)) > 0.5, latent=latent,
                         reward=rng.random(steps), terms=rng.random((steps, 2)),
                         term_names=("track_lin_vel", "torque"), dt=0.02)


@pytest.fixture(scope="module")
def written(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, EpisodeArrays]:
    path = tmp_path_factory.mktemp("mcap") / "kick.mcap"
    ep = _episode()
    write_episode(path, load_model(), ep, {"policy": "bmi", "motion": "kick"})
    return path, ep


def test_file_is_complete_and_crc_valid(written: tuple[Path, EpisodeArrays]) -> None:
    path, ep = written
    assert not list(path.parent.glob(".*.part"))
    with open(path, "rb") as f:
        reader = make_reader(f, validate_crcs=True)
        summary = reader.get_summary()
        assert summary is not None
        schemas = {s.name for s in summary.schemas.values()}
        assert {"foxglove.FrameTransforms", "foxglove.SceneUpdate"} <= schemas
        counts = {summary.channels[c].topic: n
                  for c, n in summary.statistics.channel_message_counts.items()}
        assert set(counts) == set(TOPICS)
        for topic, n in counts.items():
            assert n == (1 if topic == "/scene" else len(ep.qpos)), topic
        messages = list(reader.iter_messages())  # reads every chunk, checking its CRC
        metadata = {m.name: m.metadata for m in reader.iter_metadata()}
    assert metadata["bmi"]["motion"] == "kick"
    assert len(messages) == 8 * len(ep.qpos) + 1


def _published(name: str) -> Any:
    """Foxglove's published schema ``name`` (as foxglove-sdk ships it): a message class."""
    schema = getattr(foxglove.messages, name.removeprefix("foxglove.")).get_schema()
    assert (schema.name, schema.encoding) == (name, "protobuf")
    files = descriptor_pb2.FileDescriptorSet.FromString(schema.data)
    pool = descriptor_pool.DescriptorPool()
    for file in files.file:
        pool.Add(file)
    return message_factory.GetMessageClass(pool.FindMessageTypeByName(name)), schema.data


def _read(path: Path) -> dict[str, list[tuple[int, dict]]]:
    """Every message by topic: JSON channels parsed, Foxglove channels decoded with the
    published schema (the file's schema record must be that schema, byte for byte)."""
    by_topic: dict[str, list[tuple[int, dict]]] = {}
    with open(path, "rb") as f:
        for schema, channel, message in make_reader(f).iter_messages(log_time_order=True):
            if schema.name.startswith("foxglove."):
                cls, data = _published(schema.name)
                assert (schema.encoding, channel.message_encoding) == ("protobuf", "protobuf")
                assert schema.data == data, schema.name
                decoded = cls.FromString(message.data)
                value = json_format.MessageToDict(decoded, preserving_proto_field_name=True,
                                                  always_print_fields_with_no_presence=True)
            else:
                assert (schema.encoding, channel.message_encoding) == ("jsonschema", "json")
                value = json.loads(message.data)
            by_topic.setdefault(channel.topic, []).append((message.log_time, value))
    return by_topic


def test_foxglove_messages_decode_with_the_published_schemas(
        written: tuple[Path, EpisodeArrays]) -> None:
    by_topic = _read(written[0])
    entity = by_topic["/scene"][0][1]["entities"][0]
    # every field of foxglove.SceneEntity is there, the ones we leave empty included
    assert {"timestamp", "frame_id", "id", "lifetime", "frame_locked", "metadata", "arrows",
            "cubes", "spheres", "cylinders", "lines", "triangles", "texts", "models"} <= set(entity)
    assert entity["frame_locked"] is True
    transform = by_topic["/tf"][0][1]["transforms"][0]
    assert {"timestamp", "parent_frame_id", "child_frame_id", "translation",
            "rotation"} <= set(transform)
    assert transform["timestamp"] == "1970-01-01T00:00:00.020Z"  # sim time 0.02 s


def test_decoded_values_equal_the_rollout(written: tuple[Path, EpisodeArrays]) -> None:
    path, ep = written
    by_topic = _read(path)
    times = [t for t, _ in by_topic["/robot/state"]]
    assert times == [round((k + 1) * 0.02 * 1e9) for k in range(len(ep.qpos))]
    for k, (_, msg) in enumerate(by_topic["/robot/state"]):
        assert msg["base_position"]["z"] == pytest.approx(ep.qpos[k, 2])
        assert [msg["joint_positions"][n] for n in JOINT_NAMES] == pytest.approx(ep.qpos[k, 7:])
        assert [msg["joint_torques"][n] for n in JOINT_NAMES] == pytest.approx(ep.torque[k])
    ref = by_topic["/reference/state"][3][1]
    assert [ref["joint_positions"][n] for n in JOINT_NAMES] == pytest.approx(ep.target[3, 9:])
    assert by_topic["/latent"][2][1]["amplitude"] == pytest.approx(ep.latent[2, 2])
    assert by_topic["/reward"][5][1]["terms"]["torque"] == pytest.approx(ep.terms[5, 1])
    assert by_topic["/contacts"][1][1]["left_foot"] == bool(ep.contacts[1, 1])
    tf = by_topic["/tf"][4][1]["transforms"]
    base = next(x for x in tf if x["child_frame_id"] == "base")
    assert base["translation"]["z"] == pytest.approx(ep.qpos[4, 2])
    assert base["rotation"]["w"] == pytest.approx(1.0)  # x, y, z, w order
    scene = by_topic["/scene"][0][1]
    frames = {e["frame_id"] for e in scene["entities"]}
    assert {"base", "left_foot", "right_foot"} <= frames


def test_video_switch_writes_a_gif_per_motion_or_says_why(tmp_path: Path) -> None:
    from bmi.config import EvaluateConfig, from_dict
    from bmi.eval.episode_files import write_videos
    from bmi.eval.rollout import Episode
    from tests.conftest import profile

    on = from_dict(EvaluateConfig, profile("smoke")["evaluate"] | {"video": True}, "evaluate")
    off = from_dict(EvaluateConfig, profile("smoke")["evaluate"], "evaluate")
    episodes = [Episode("kick", 0, _episode(4), False, np.zeros(4, bool)),
                Episode("jump", 1, _episode(4), True, np.zeros(4, bool))]
    (tmp_path / "off").mkdir()
    write_videos(tmp_path / "off", off, ["kick", "jump"], episodes)
    assert (tmp_path / "off/SKIPPED.txt").read_text().startswith("videos are off")
    (tmp_path / "on").mkdir()
    write_videos(tmp_path / "on", on, ["kick", "jump"], episodes)
    skipped = tmp_path / "on/SKIPPED.txt"
    if skipped.exists():  # no GL library here: the reason is recorded
        assert "no OpenGL backend" in skipped.read_text()
    else:
        assert sorted(p.name for p in (tmp_path / "on").glob("*.gif")) == ["jump.gif",
                                                                          "kick.gif"]


def test_the_beside_strip_draws_the_first_seconds_of_the_named_motions(tmp_path: Path) -> None:
    from PIL import Image

    from bmi.config import EvaluateConfig, from_dict
    from bmi.eval.episode_files import write_beside
    from bmi.eval.rollout import Episode
    from bmi.robot.kinematics import load_model
    from tests.conftest import profile

    cfg = from_dict(EvaluateConfig, profile("smoke")["evaluate"]
                    | {"beside_motions": ["kick"], "beside_seconds": 0.06}, "evaluate")
    episodes = [Episode("kick", 0, _episode(8), False, np.zeros(8, bool)),
                Episode("jump", 1, _episode(8), True, np.zeros(8, bool))]
    written = write_beside(tmp_path, cfg, load_model(), ["kick", "jump"], episodes)
    skipped = tmp_path / "SKIPPED.txt"
    if skipped.exists():  # no GL library here: the reason is recorded
        assert not written and "no OpenGL backend" in skipped.read_text()
        return
    assert written and sorted(p.name for p in tmp_path.iterdir()) == ["kick_beside.gif",
                                                                     "kick_beside.png"]
    assert Image.open(tmp_path / "kick_beside.gif").n_frames == 2  # 3 steps, every 2nd


def test_live_replay_sends_every_message_unchanged_and_paced(
        written: tuple[Path, EpisodeArrays], tmp_path: Path) -> None:
    """``bmi view live``'s replay, recorded by an MCAP sink instead of the WebSocket
    server: the same topics, schemas, log times and bytes; waits follow the log times."""
    import foxglove

    from bmi.view.live import replay_mcap

    source, ep = written
    context = foxglove.Context()
    copy = tmp_path / "copy.mcap"
    writer = foxglove.open_mcap(copy, context=context)
    waits: list[float] = []
    sent = replay_mcap(source, context, speed=1.0, sleep=waits.append)  # no real sleep
    writer.close()

    def messages(path: Path) -> list[tuple]:
        with open(path, "rb") as f:
            return [(c.topic, s.name, s.encoding, s.data, m.log_time, m.data)
                    for s, c, m in make_reader(f).iter_messages(log_time_order=True)]

    assert messages(copy) == messages(source) and sent == 8 * len(ep.qpos) + 1
    # each message waits until its log time (real time since the first, /scene at 0):
    # the last step's messages are due 7 x 0.02 s after it
    assert 0.1 < max(waits) <= len(ep.qpos) * ep.dt


def test_live_replay_of_a_missing_or_broken_file_names_it(tmp_path: Path) -> None:
    import foxglove

    from bmi.errors import BmiError
    from bmi.view.live import replay_mcap

    with pytest.raises(BmiError, match="nope.mcap: MCAP file not found"):
        replay_mcap(tmp_path / "nope.mcap", foxglove.Context())
    (tmp_path / "bad.mcap").write_bytes(b"\x89MCAP0\r\n garbage")
    with pytest.raises(BmiError, match="bad.mcap: not a readable MCAP file"):
        replay_mcap(tmp_path / "bad.mcap", foxglove.Context(), speed=0)


def test_live_server_starts_on_a_free_port_and_stops(written: tuple[Path, EpisodeArrays]
                                                     ) -> None:
    import foxglove

    server = foxglove.start_server(port=0, context=foxglove.Context())
    assert server.port > 0
    server.stop()
