"""The tuner's shared pieces: the Kubernetes schema an HPA manifest is held to, and a small scenario whose
baselines trade cost against violations."""

import kubernetes_validate

from scaling_plane.analysis import tuning
from scaling_plane.model.scenario import load_preset
from scaling_plane.model.traces import Diurnal, generate

KUBERNETES = "1.33"
"""The Kubernetes the HPA manifest is held to: the first whose autoscaling/v2 HPAScalingRules has
`tolerance` (HPAConfigurableTolerance); strict validation against 1.32 or earlier refuses that field."""


def hpa_problems(manifest) -> list[str]:
    """The API's schema (strict: no field it does not know), then the bounds the schema cannot say."""
    try:
        kubernetes_validate.validate(manifest, KUBERNETES, strict=True)
    except kubernetes_validate.ValidationError as exc:
        return [f"{'.'.join(map(str, exc.path))}: {exc.message}"]
    return tuning.validate_hpa(manifest)


def small_scenario():
    """The paper's tiers with node counts 1..12, starting on xlarge, over a noisy two-cycle day: the
    baselines' settings trade cost against violations here (on the paper preset they do not)."""
    sc = load_preset("paper")
    x = generate(Diurnal(steps=96, mean=100, amplitude=60, period=48, noise=5, seed=1))
    return sc.updated(node_counts=list(range(1, 13)), workload={**sc.workload.model_dump(), "intensities": list(x)},
                      control={**sc.control.model_dump(), "start_tier": "xlarge"})
