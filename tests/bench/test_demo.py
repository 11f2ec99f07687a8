"""The main job writes its whole report folder, and recording it does not change the episode."""
import pytest

from handoverkit.bench.demo import run_demo
from handoverkit.bench.episode import EpisodeSpec, run_episode
from handoverkit.bench.policies import POLICIES
from handoverkit.sim.scenes import SCENES


@pytest.mark.episode
@pytest.mark.sim
def test_the_main_job_writes_a_report_with_video_images_and_outcomes(tmp_path):
    outcome = run_demo(tmp_path)
    for name in ("report.md", "episode.mp4", "timeline.png", "outcome.json", "episodes.jsonl", "perception.png"):
        assert (tmp_path / name).stat().st_size > 100, name
    assert len(list((tmp_path / "images").glob("*.png"))) >= 4
    text = (tmp_path / "report.md").read_text()
    assert outcome.status.value in text and "perception.png" in text and "MediaPipe keypoints" in text
    # The same seed without the recorder: the report's snapshots draw their sensor noise apart.
    plain = run_episode(EpisodeSpec(scene_name="open-palm-tennis-ball", scene=SCENES.get("open-palm-tennis-ball"), seed=0),
                        POLICIES.get("soft-open-palm").build)
    assert (plain.status, plain.events) == (outcome.status, outcome.events)


@pytest.mark.episode
@pytest.mark.sim
def test_a_scene_without_the_default_cameras_records_with_its_own(tmp_path):
    """The dexterous scene has only its two handover cameras; its picture shows both clouds."""
    outcome = run_demo(tmp_path, scene_name="dexterous-ur5e-tennis-ball", policy="dexterous-ahg",
                       overrides=("model=ahg-small",))  # as the README runs it
    assert (tmp_path / "episode.mp4").stat().st_size > 100 and (tmp_path / "perception.png").stat().st_size > 100
    text = (tmp_path / "report.md").read_text()
    assert outcome.status.value in text and "the dex-high camera" in text and "precise object points" in text


def test_the_demo_takes_config_overrides_and_refuses_bad_ones_before_writing(tmp_path):
    import pytest

    from handoverkit.core.errors import ConfigError

    with pytest.raises(ConfigError, match="squeeze_rad"):
        run_demo(tmp_path / "bad", scene_name="dexterous-ur5e-tennis-ball", policy="dexterous-ahg",
                 overrides=("squeeze_rad=-1",))
    assert not (tmp_path / "bad").exists()
