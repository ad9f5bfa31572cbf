"""Tuned settings in the formats people deploy: an HPA v2 manifest, the Spanner autoscaler's
JSON configuration, and a scenario JSON (for DiagonalScale and every other policy).

The mappings rest on the model's reading of the real controllers (docs/baselines.md):
a node is a replica (HPA) or a Spanner node, the scenario's node counts bound the size
(minReplicas/maxReplicas, minSize/maxSize), and utilization u = required throughput / T
stands in for the CPU utilization both controllers measure. docs/tuning.md says more.

Field names and shapes (read 2026-12-16):
* HPA: autoscaling/v2 HorizontalPodAutoscalerSpec, MetricSpec, ResourceMetricSource,
  MetricTarget, HorizontalPodAutoscalerBehavior, HPAScalingRules, as documented by the
  generated Kubernetes clients (kubernetes-client/python, kubernetes/docs/V2*.md):
  stabilizationWindowSeconds is an int from 0 to 3600; tolerance is a Quantity (a string)
  on each direction's HPAScalingRules, "a beta field [that] requires the
  HPAConfigurableTolerance feature gate"; averageUtilization is an int percentage.
* Spanner: cloudspannerecosystem/autoscaler, poller/README.md, "Configuration parameters"
  and "Metrics parameters": projectId, instanceId, units, minSize, maxSize,
  scalingMethod (STEPWISE, LINEAR, DIRECT), stepSize, overloadStepSize,
  scaleOutCoolingMinutes, scaleInCoolingMinutes, overloadCoolingMinutes, and metrics
  [{name: high_priority_cpu, regional_threshold, regional_margin}] in percent.
"""

from __future__ import annotations

import json
import math

import yaml

from ...model.scenario import Scenario

MAX_WINDOW_SECONDS = 3600  # HPAScalingRules.stabilizationWindowSeconds: "less than or equal to 3600 (one hour)"
OVERLOAD_UTILIZATION = 0.9  # fixed in the Spanner autoscaler (OVERLOAD_THRESHOLD = 90, docs/baselines.md)


# ---------------------------------------------------------------------------- HPA v2
def hpa_manifest(scenario: Scenario, name: str = "database", target_kind: str = "StatefulSet") -> tuple[dict, list[str]]:
    """An autoscaling/v2 HorizontalPodAutoscaler with the scenario's HPA settings, and notes on
    what did not map exactly."""
    hpa = scenario.policies.hpa
    notes = []
    window = round(hpa.scale_down_window_minutes * 60)
    if window > MAX_WINDOW_SECONDS:
        notes.append(f"the scale-down window of {hpa.scale_down_window_minutes:g} minutes is longer than the API's "
                     f"{MAX_WINDOW_SECONDS} s: written as {MAX_WINDOW_SECONDS}")
        window = MAX_WINDOW_SECONDS
    percent = round(hpa.target_utilization * 100)
    if abs(percent - hpa.target_utilization * 100) > 1e-9:
        notes.append(f"target utilization {hpa.target_utilization:g} rounded to {percent}% (averageUtilization is an integer)")
    tolerance = _quantity(hpa.tolerance)
    notes.append("tolerance is set per direction in behavior; it is a beta field that needs the "
                 "HPAConfigurableTolerance feature gate (without it, set --horizontal-pod-autoscaler-tolerance)")
    manifest = {
        "apiVersion": "autoscaling/v2",
        "kind": "HorizontalPodAutoscaler",
        "metadata": {"name": name},
        "spec": {
            "scaleTargetRef": {"apiVersion": "apps/v1", "kind": target_kind, "name": name},
            "minReplicas": min(scenario.node_counts),
            "maxReplicas": max(scenario.node_counts),
            "metrics": [{"type": "Resource", "resource": {
                "name": "cpu", "target": {"type": "Utilization", "averageUtilization": percent}}}],
            "behavior": {
                "scaleUp": {"stabilizationWindowSeconds": 0, "tolerance": tolerance},
                "scaleDown": {"stabilizationWindowSeconds": window, "tolerance": tolerance},
            },
        },
    }
    return manifest, notes


def _quantity(value: float) -> str:
    """A Kubernetes Quantity for a fraction: a plain decimal ("0.1"), as the API accepts."""
    text = f"{value:.6f}".rstrip("0").rstrip(".")
    return text or "0"


def validate_hpa(manifest: dict) -> list[str]:
    """Problems with an HPA v2 manifest's values that the API's schema cannot say: its documented
    bounds (empty: none). The field names, types and required fields are the schema's, which
    tests/analysis/tuning/test_tune.py holds the written manifest to (kubernetes-validate, strict)."""
    problems: list[str] = []
    if manifest["apiVersion"] != "autoscaling/v2" or manifest["kind"] != "HorizontalPodAutoscaler":
        problems.append("hpa: apiVersion must be autoscaling/v2 and kind HorizontalPodAutoscaler")
    spec = manifest["spec"]
    if spec.get("minReplicas", 1) < 1 or spec["maxReplicas"] < spec.get("minReplicas", 1):
        problems.append("hpa.spec: need 1 <= minReplicas <= maxReplicas")
    for direction, rules in spec.get("behavior", {}).items():
        w = rules.get("stabilizationWindowSeconds", 0)
        if not 0 <= w <= MAX_WINDOW_SECONDS:
            problems.append(f"hpa.spec.behavior.{direction}.stabilizationWindowSeconds: must be 0 to 3600 (got {w})")
        if "tolerance" in rules:
            try:
                ok = float(rules["tolerance"]) >= 0
            except ValueError:
                ok = False
            if not ok:
                problems.append(f"hpa.spec.behavior.{direction}.tolerance: must be a quantity >= 0")
    for i, m in enumerate(spec.get("metrics", [])):
        target = m.get("resource", {}).get("target", {})
        if target.get("type") == "Utilization" and not 0 < target.get("averageUtilization", 0):
            problems.append(f"hpa.spec.metrics[{i}]: averageUtilization must be a positive percentage")
    return problems


def to_yaml(value) -> str:
    """Block YAML, keys in the manifest's order (PyYAML's safe writer)."""
    return yaml.safe_dump(value, sort_keys=False, default_flow_style=False)


# ---------------------------------------------------------------------------- Spanner
def spanner_config(scenario: Scenario, method: str, project: str = "PROJECT_ID",
                   instance: str = "INSTANCE_ID") -> tuple[list[dict], list[str]]:
    """The Spanner autoscaler's configuration (a JSON array of one instance) and notes."""
    sp = scenario.policies.spanner
    notes = []
    if abs(sp.overload_utilization - OVERLOAD_UTILIZATION) > 1e-9:
        notes.append(f"overload utilization {sp.overload_utilization:g} cannot be deployed: the autoscaler fixes it "
                     f"at {OVERLOAD_UTILIZATION:g}")
    minutes = {}
    for key, value in (("scaleOutCoolingMinutes", sp.scale_out_cooldown_minutes),
                       ("scaleInCoolingMinutes", sp.scale_in_cooldown_minutes),
                       ("overloadCoolingMinutes", sp.overload_cooldown_minutes)):
        whole = math.ceil(round(value, 9))  # the model rounds cooldowns up to whole steps anyway
        if whole != value:
            notes.append(f"{key} {value:g} rounded up to {whole} minutes")
        minutes[key] = whole
    config = {
        "projectId": project, "instanceId": instance, "units": "NODES",
        "minSize": min(scenario.node_counts), "maxSize": max(scenario.node_counts),
        "scalingMethod": method.upper(),
        **({"stepSize": sp.step_size, "overloadStepSize": sp.overload_step_size} if method == "stepwise" else {}),
        **minutes,
        "metrics": [{"name": "high_priority_cpu", "regional_threshold": _percent(sp.high_utilization),
                     "regional_margin": _percent(sp.margin)}],
    }
    return [config], notes


def _percent(fraction: float) -> float | int:
    value = round(fraction * 100, 6)
    return int(value) if value == int(value) else value


def deployables(scenario: Scenario, policy: str) -> dict[str, tuple[str, list[str]]]:
    """file name -> (text, notes) of every deployable output for a tuned scenario."""
    out = {"scenario.json": (scenario.to_json() + "\n", [])}
    if policy == "hpa":
        manifest, notes = hpa_manifest(scenario)
        problems = validate_hpa(manifest)
        if problems:  # a bug here, not the user's: say so rather than write a manifest the API refuses
            raise ValueError("; ".join(problems))
        out["hpa.yaml"] = (to_yaml(manifest), notes)
    elif policy.startswith("spanner_"):
        config, notes = spanner_config(scenario, policy.removeprefix("spanner_"))
        out["spanner.json"] = (json.dumps(config, indent=2) + "\n", notes)
    return out
