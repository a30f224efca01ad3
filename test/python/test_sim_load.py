"""Loading a scenario through the module: from a file or a dict, with overrides and a plant
file; bad input raises ValueError naming the key, with the runner's own message."""
import os

import pytest
import yaml

from swarm_teleop import Sim, load_scenario


def test_file_loads_with_its_values(scenarios):
    sc = load_scenario(os.path.join(scenarios, "square_passage.yaml"))
    assert (sc.name, sc.num_uavs, sc.duration_s, sc.physics_hz, sc.seed) == ("square_passage", 4, 30.0, 1000, 1)
    assert sc.pass_line_north_m == pytest.approx(0.6)
    assert sc.device_half_edge_m == pytest.approx(0.06)


def test_dict_equals_its_file(scenarios):
    path = os.path.join(scenarios, "tetrahedron_ground_obstacle.yaml")
    with open(path) as f:
        d = yaml.safe_load(f)
    assert load_scenario(d).resolved_yaml == load_scenario(path).resolved_yaml


def test_overrides_as_dict_and_as_strings(scenarios):
    path = os.path.join(scenarios, "square_passage.yaml")
    a = load_scenario(path, overrides={"seed": 7, "network.delay_ms": 50, "sets.control": [1, 2]})
    b = load_scenario(path, overrides=["seed=7", "network.delay_ms=50", "sets.control=[1, 2]"])
    assert a.seed == 7 and a.resolved_yaml == b.resolved_yaml
    assert "delay_ms: 50" in a.resolved_yaml


@pytest.mark.parametrize("overrides, key", [
    ({"vp.no_such_key": 1}, "vp.no_such_key"),
    ({"duration_s": -1}, "duration_s"),
    ({"network.delay_ms": "fast"}, "network.delay_ms"),
    ({"uavs.count": 3}, "uavs"),
    ({"faults": [{"kind": "no_such_fault", "uav": 1, "at_s": 1.0}]}, "faults[0].kind"),
])
def test_bad_override_names_its_key(scenarios, overrides, key):
    with pytest.raises(ValueError) as e:
        load_scenario(os.path.join(scenarios, "square_passage.yaml"), overrides=overrides)
    assert key in str(e.value)
    assert "square_passage.yaml" in str(e.value)


def test_bad_dict_key_is_named_and_the_source_is_the_dict(scenarios):
    with open(os.path.join(scenarios, "square_passage.yaml")) as f:
        d = yaml.safe_load(f)
    d["operator"]["stifness_Npm"] = 100  # a typo
    with pytest.raises(ValueError) as e:
        Sim(d)
    assert "operator.stifness_Npm" in str(e.value)
    assert str(e.value).startswith("<dict>")


def test_malformed_input(tmp_path, scenarios):
    with pytest.raises(ValueError, match="cannot open file"):
        load_scenario(str(tmp_path / "missing.yaml"))
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: [unclosed\n")
    with pytest.raises(ValueError, match="YAML syntax error"):
        load_scenario(str(bad))
    with pytest.raises(ValueError, match="expected 'key=value'"):
        load_scenario(os.path.join(scenarios, "square_passage.yaml"), overrides=["seed"])
    with pytest.raises(ValueError, match="a YAML file's path or a dict"):
        load_scenario(42)
    with pytest.raises(ValueError):
        load_scenario(os.path.join(scenarios, "square_passage.yaml"), overrides={"seed": float("nan")})


def test_plant_file_adds_its_sections(tmp_path, scenarios):
    with open(os.path.join(scenarios, "square_passage.yaml")) as f:
        d = yaml.safe_load(f)
    op = d.pop("operator")
    system = tmp_path / "system.yaml"
    system.write_text(yaml.safe_dump(d))
    plant = tmp_path / "plant.yaml"
    plant.write_text(yaml.safe_dump({"operator": op}))
    both = load_scenario(str(system), plant=str(plant))
    assert both.resolved_yaml == load_scenario(os.path.join(scenarios, "square_passage.yaml")).resolved_yaml
    with pytest.raises(ValueError, match="already given by"):
        load_scenario(os.path.join(scenarios, "square_passage.yaml"), plant=[str(plant)])
