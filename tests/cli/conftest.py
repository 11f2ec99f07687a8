"""Fixtures of the command-line tests."""
import pytest


@pytest.fixture(scope="module")
def small_affordance_weights(tmp_path_factory):
    """Small untrained affordance weights: a command's plumbing does not depend on what the net learned."""
    pytest.importorskip("torch")
    from handoverkit.learning.affordance_model import AffordanceNetConfig, build_affordance_net, save_affordance_net

    path = tmp_path_factory.mktemp("w") / "aff.pt"
    cfg = AffordanceNetConfig(channels=(8, 16), input_width_px=64, input_height_px=48)
    save_affordance_net(build_affordance_net(cfg), cfg, path, {"command": "test"})
    return str(path)


@pytest.fixture
def fake_batch(monkeypatch):
    """The batch runner replaced by one that returns a made-up success per job (no episode, its
    object in the metrics); the list it returns fills with the jobs it was given."""
    from handoverkit.core.outcomes import EpisodeOutcome, EpisodeStatus, Timings

    jobs: list = []

    def run(fn, todo, **kw):
        for j in todo:
            jobs.append(j)
            yield EpisodeOutcome(episode_id=f"{j.spec.scene_name}/{j.policy}/{j.spec.seed}", scene=j.spec.scene_name,
                                 policy=j.policy, seed=j.spec.seed, status=EpisodeStatus.SUCCESS, reason="",
                                 timings=Timings(), max_human_force_n=0.0, metrics={"object": j.spec.scene.object})

    monkeypatch.setattr("handoverkit.bench.batch.run_batch", run)
    return jobs
