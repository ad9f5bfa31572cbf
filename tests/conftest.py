import copy

import pytest

from scaling_plane import Scenario

TINY = {
    "name": "tiny",
    "node_counts": [1, 2],
    "tiers": [
        {"name": "t1", "cpu": 2, "ram_gb": 4, "bandwidth_gbps": 1, "iops": 2000, "cost": 0.5},
        {"name": "t2", "cpu": 4, "ram_gb": 8, "bandwidth_gbps": 2, "iops": 4000, "cost": 1.0},
    ],
    "coefficients": {"a": 4, "b": 2, "c": 1, "d": 1, "eta": 1, "mu": 0.5, "theta": 1, "kappa": 1000, "omega": 0.1, "rho": 1},
    "weights": {"alpha": 10, "beta": 10, "gamma": 1, "delta": 0.001},
    "sla": {"max_latency": 10, "throughput_buffer": 1.1},
    "workload": {"intensities": [10], "read_ratio": 0.7, "throughput_per_intensity": 100},
    "control": {"start_nodes": 1, "start_tier": "t1", "node_move_penalty": 2, "tier_move_penalty": 1},
}


@pytest.fixture
def tiny_data():
    return copy.deepcopy(TINY)


@pytest.fixture
def tiny(tiny_data):
    return Scenario.model_validate(tiny_data)
