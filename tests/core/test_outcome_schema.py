"""The results schema shipped with the package (core/outcome_schema.json) describes exactly the
fields `EpisodeOutcome.to_json` writes, outcomes validate against it, and a real episode's time
fields agree with its events as docs/results_format.md says they do."""
import dataclasses
import json
from pathlib import Path

import pytest

from handoverkit.core.outcomes import EpisodeOutcome, EpisodeStatus, Timings, outcome_schema

DOCS = Path(__file__).parents[2] / "docs" / "results_format.md"


def _outcome(**changes):
    base = EpisodeOutcome(episode_id="pinch-banana/soft-open-palm/3", scene="pinch-banana", policy="soft-open-palm",
                          seed=3, status=EpisodeStatus.SUCCESS, reason="held in the goal region",
                          timings=Timings(perception_s=0.5, planning_s=0.1, execution_s=4.0, total_s=5.0, sim_time_s=12.0),
                          max_human_force_n=2.5, release_time_s=5.8, events=[[0.0, "perceive"], [7.74, "release sensed"]],
                          metrics={"object": "banana", "hold": "pinch", "final_object_position_m": [0.4, 0.0, 1.0]})
    return dataclasses.replace(base, **changes)


def test_the_schema_names_every_field_of_an_outcome_and_the_docs_describe_each():
    schema = outcome_schema()
    assert set(schema["properties"]) == {f.name for f in dataclasses.fields(EpisodeOutcome)}
    assert set(schema["properties"]["timings"]["properties"]) == {f.name for f in dataclasses.fields(Timings)}
    assert schema["properties"]["status"]["enum"] == [s.value for s in EpisodeStatus]
    assert set(schema["required"]) == {f.name for f in dataclasses.fields(EpisodeOutcome)
                                       if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING}
    text = DOCS.read_text()
    for name in [*schema["properties"], *schema["properties"]["timings"]["properties"],
                 *schema["properties"]["metrics"]["properties"]]:
        assert f"`{name}`" in text, f"docs/results_format.md does not describe {name}"


def test_outcomes_validate_and_bad_ones_do_not():
    jsonschema = pytest.importorskip("jsonschema")
    validator = jsonschema.Draft202012Validator(outcome_schema())
    validator.validate(json.loads(_outcome().to_json()))
    validator.validate(json.loads(_outcome(release_time_s=None, metrics={}, events=[]).to_json()))
    for bad in ({"status": "won"}, {"seed": "3"}, {"max_human_force_n": -1.0}, {"colour": "red"},
                {"events": [[1.0]]}, {"timings": {"total_s": 1.0, "wall_s": 2.0}}):
        with pytest.raises(jsonschema.ValidationError):
            validator.validate({**json.loads(_outcome().to_json()), **bad})


@pytest.mark.sim
@pytest.mark.episode
def test_a_real_episode_validates_and_its_release_times_agree_with_its_events():
    jsonschema = pytest.importorskip("jsonschema")
    from handoverkit.bench.episode import EpisodeSpec, run_episode
    from handoverkit.bench.oracle import OracleParallelJaw
    from handoverkit.sim.config import GiverConfig, HoldType, SceneConfig

    spec = EpisodeSpec(scene_name="pinch-banana", scene=SceneConfig(object="banana", giver=GiverConfig(hold=HoldType.PINCH)),
                       seed=3)
    outcome = run_episode(spec, OracleParallelJaw)
    line = outcome.to_json()
    jsonschema.Draft202012Validator(outcome_schema()).validate(json.loads(line))
    assert EpisodeOutcome.from_json(line).to_json() == line
    sensed = [t for t, e in outcome.events if e == "release sensed"]
    assert outcome.status is EpisodeStatus.SUCCESS and outcome.release_time_s is not None and len(sensed) == 1
    # release_time_s is the giver's true release; the robot senses it after that, by the sensing latency
    assert outcome.metrics["sensing"]["release_decision_correct"] is True
    assert outcome.release_time_s <= sensed[0] <= outcome.timings.sim_time_s
    assert all(0.0 <= t <= outcome.timings.sim_time_s for t, _ in outcome.events)
