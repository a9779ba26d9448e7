"""The twin's cup vacuum (plant.py): a pumped cup seals only resting on the floor, after the
time its vacuum needs; a peeled cup loses vacuum and does not re-seal under the load."""

from __future__ import annotations

import math

import numpy as np
import pytest
from test_sim_plant import hold

from sim_gait_pd import lift_vector
from wbrd_sim.params import load_sim_params
from wbrd_sim.plant import Plant


@pytest.fixture
def plant():
    p = Plant.from_params(load_sim_params())
    yield p
    p.close()


def test_a_pumped_cup_on_the_floor_seals_after_its_vacuum_time(plant):
    level, tau, on = plant.vacuum_level, plant.vacuum_tau, plant.seal_on
    t_seal = tau * math.log(level / (level - on))  # 0.110 s with the defaults
    assert plant.sealed() == (True, True) and plant.vacuum == [level, level]
    plant.set_pumps([1, 0])  # front released: open at once
    assert plant.holding() == (True, False)
    hold(plant, np.zeros(5), 10, ff=0.5)  # 0.5 s resting (half the weight on it), vents
    assert plant.vacuum[1] < 0.5 and plant.sealed() == (True, False)  # 60 e^-5 kPa
    plant.set_pumps([1, 1])  # front pump on, cup resting
    steps = 0
    while not plant.holding()[1]:
        plant.step(1)
        steps += 1
        assert steps < 1000, "a resting, pumped cup must seal"
    assert steps * plant.dt == pytest.approx(t_seal, abs=2 * plant.dt)
    assert plant.sealed() == (True, True) and plant.vacuum[1] >= on


def test_the_sensor_reports_release_with_hysteresis(plant):
    plant.set_pumps([1, 0])
    assert plant.holding() == (True, False)  # the constraint goes at once
    t_off = plant.vacuum_tau * math.log(plant.vacuum_level / plant.seal_off)  # 0.088 s
    n = int(t_off / plant.dt)
    plant.step(n - 2)
    assert plant.sealed()[1]  # vacuum still above seal_off
    plant.step(4)
    assert not plant.sealed()[1]


def test_a_pumped_cup_in_the_air_never_builds_vacuum(plant):
    plant.set_pumps([1, 0])
    L = lift_vector(plant.lengths, np.zeros(5), "rear", 0.03)
    hold(plant, L, 20)
    plant.set_pumps([1, 1])  # front cup 3 cm above the floor
    hold(plant, L, 20)
    assert plant.holding() == (True, False) and plant.vacuum[1] < 0.01


def test_a_peeled_cup_does_not_reseal_while_the_load_pulls_it_off():
    """seal_loss scenario: the cantilevered chain peels its only cup. Before the vacuum model
    the cup re-sealed on the next millisecond (~220 losses per second); now it stays open."""
    p = Plant.from_params(load_sim_params("seal_loss"))
    try:
        p.set_pumps([1, 0])
        L = lift_vector(p.lengths, np.zeros(5), "rear", 0.03)
        held = []
        for _ in range(40):  # 2 s
            hold(p, L, 1)
            held.append(p.holding()[0])
        assert p.seal_losses >= 1
        assert p.seal_losses <= 3, f"{p.seal_losses} seal losses in 2 s: the cup keeps re-sealing"
        first_loss = held.index(False)
        assert sum(held[first_loss:]) <= 2, "a peeled cup must stay open while the load pulls"
        assert not p.sealed()[0]
    finally:
        p.close()
