"""Checks of a scenario: its steps name instances and motions of its environment."""

from __future__ import annotations

from kbtool.io.yaml_source import SourceDoc
from kbtool.knowledge.checks.common import check_known
from kbtool.knowledge.context import Context
from kbtool.knowledge.paths import resolve_reference
from kbtool.knowledge.schema import Environment, ObjectKnowledge
from kbtool.knowledge.schema.scenario import Scenario


def check_scenario(ctx: Context, doc: SourceDoc, scenario: Scenario) -> None:
    """Check the steps against the scenario's environment, when it is in this run."""
    envs = [
        (p, m)
        for p, m in ctx.models.items()
        if isinstance(m, Environment) and m.name == scenario.environment
    ]
    if not envs:
        ctx.warn(
            "unknown-environment",
            doc,
            ("environment",),
            f"environment '{scenario.environment}' is not among the files checked",
            "validate the knowledge folder that holds it to check the steps",
        )
        return
    env_path, env = envs[0]
    objects: dict[str, ObjectKnowledge] = {}
    for inst in env.instances:
        try:
            path = resolve_reference(inst.object, env_path, ctx.root, allow_outside=True)
        except Exception:  # reported by the environment's own checks
            continue
        model = ctx.models.get(path)
        if isinstance(model, ObjectKnowledge):
            objects[inst.name] = model
    names = {inst.name for inst in env.instances}
    spots = {s.name for s in env.spots} | {
        f"{n}/{s.name}" for n, k in objects.items() for s in k.spots
    }
    supports = {f"{n}/{s.name}": s.size for n, k in objects.items() for s in k.supports} | {
        f"{inst.name}/{s.name}": s.size for inst in env.instances for s in inst.supports
    }
    for i, step in enumerate(scenario.steps):
        if step.spot is not None:
            check_known(ctx, doc, ("steps", i, "spot"), step.spot, spots, "spot")
        if step.hold is not None:
            check_known(
                ctx, doc, ("steps", i, "hold"), step.hold, names, "instance", "unknown-instance"
            )
        for field in ("bring", "place"):
            where = getattr(step, field)
            if where is None:
                continue
            if where.surface is not None and check_known(
                ctx, doc, ("steps", i, field, "surface"), where.surface, supports, "support surface"
            ):
                size = supports[where.surface]
                if abs(where.xy[0]) > size[0] / 2 or abs(where.xy[1]) > size[1] / 2:
                    ctx.add(
                        "off-surface",
                        doc,
                        ("steps", i, field, "xy"),
                        f"xy {list(where.xy)} is off the support surface '{where.surface}' "
                        f"({size[0]} x {size[1]} m, centred on its frame)",
                        f"keep |x| <= {size[0] / 2} and |y| <= {size[1] / 2}",
                    )
            if where.relative_to is not None:
                check_known(
                    ctx,
                    doc,
                    ("steps", i, field, "relative_to"),
                    where.relative_to,
                    names,
                    "instance",
                    "unknown-instance",
                )
            if where.spot is not None:
                check_known(ctx, doc, ("steps", i, field, "spot"), where.spot, spots, "spot")
        known = check_known(
            ctx, doc, ("steps", i, "object"), step.object, names, "instance", "unknown-instance"
        )
        if step.target is not None:
            check_known(
                ctx, doc, ("steps", i, "target"), step.target, names, "instance", "unknown-instance"
            )
        if not known or step.object not in objects or step.motion is None:
            continue  # an invalid object file is reported by its own checks
        k = objects[step.object]
        motions = [m.name for m in (k.manipulate.motions if k.manipulate else [])]
        check_known(
            ctx,
            doc,
            ("steps", i, "motion"),
            step.motion,
            motions,
            f"motion of '{k.name}'",
            "unknown-name",
        )
        motion = next(
            (m for m in (k.manipulate.motions if k.manipulate else []) if m.name == step.motion),
            None,
        )
        if motion is None:
            continue
        if motion.target is None and step.target is not None:
            ctx.add(
                "unknown-name",
                doc,
                ("steps", i, "target"),
                f"motion '{step.motion}' of '{k.name}' has no target",
                "leave out 'target', or give the motion a target: {role: ..., frame: ...}",
            )
        if motion.target is not None and step.target in objects:
            frames = {f.name for f in objects[step.target].frames}
            check_known(
                ctx,
                doc,
                ("steps", i, "target"),
                motion.target.frame,
                frames,
                f"frame of '{step.target}' (the '{step.motion}' target's frame)",
                "unknown-name",
            )
