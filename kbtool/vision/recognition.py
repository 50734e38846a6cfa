"""``recognize``: multi-cue particle-filter recognition and self-localisation from knowledge.

For every frame: features are extracted once; known objects (fixed ones, and
movable ones not being searched for) are ray cast into an occlusion depth map;
then one particle filter per object runs measure / resample / update until it
converges (a ``6dof`` object with a prior too wide for the filter is found
by the global start instead, :mod:`kbtool.vision.six_dof_start`).  Particles
carry over from frame to frame; a carried frame is also searched afresh and
the two answers compared (a tracking loss when they disagree).  A fixed object
localises the camera instead: the filter estimates where the object *appears*
to be, and the difference from where the knowledge says it is corrects the
camera's (and the robot's) pose (:mod:`kbtool.vision.camera_localization`).
Each object's result is judged by :mod:`kbtool.vision.object_verdict`.
"""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np

from kbtool.errors import UsageError
from kbtool.knowledge.knowledge_base import KnowledgeBase
from kbtool.knowledge.render_scene import build_scene
from kbtool.scene.raycast import depth_map
from kbtool.scene.renderables import RenderScene
from kbtool.sensors.camera import PinholeCamera
from kbtool.sensors.image_sets import Frame
from kbtool.vision.camera_localization import (
    camera_prior,
    camera_spread,
    correct_camera,
    head_camera,
    landmark_planes,
    landmark_verdict,
    objects_camera,
    plane_check,
)
from kbtool.vision.cloud_recognition import CloudModel, CloudOptions
from kbtool.vision.confidence import (
    SecondMode,
    adopt,
    second_mode,
    separation,
)
from kbtool.vision.cue_contrast import rival_contrasts
from kbtool.vision.cue_models import ObjectModels, build_models
from kbtool.vision.depth_evidence import (
    depth_support,
    missing_depth,
    scoring_features,
    wants_dense,
)
from kbtool.vision.depth_planes import Plane
from kbtool.vision.disparity_range import with_disparity_range
from kbtool.vision.features import extract_features
from kbtool.vision.frame_context import FrameContext, cue_log_likelihoods
from kbtool.vision.frame_doubts import tracking_lost
from kbtool.vision.object_verdict import Check, object_result, with_camera
from kbtool.vision.particle_filter import Estimate, Particles, run_filter
from kbtool.vision.particle_start import (
    filter_settings,
    initial_particles,
    nearby_points,
    rival_log_prior,
    state_space,
)
from kbtool.vision.recognition_types import (
    FrameResult,
    Localization,
    ObjectResult,
    RecognitionOptions,
)
from kbtool.vision.self_localization import (
    confident_limits,
    filter_points,
    localization,
    offset_camera,
    with_depth_edges,
    with_plane_correction,
)
from kbtool.vision.six_dof_start import depth_points_world, recognize_global, wants_global

#: At most this many measured points are searched for planes (an even share).
PLANE_POINTS = 20_000


class Recognizer:
    """Recognises objects frame after frame, keeping each object's particles.

    Args:
        kb: the knowledge base.
        options: recognition options.

    Raises:
        UsageError: an unknown instance, or nothing to recognise.
        KnowledgeError: an object without a usable cue.
    """

    def __init__(self, kb: KnowledgeBase, options: RecognitionOptions) -> None:
        self.kb = kb
        self.options = with_disparity_range(kb, options)
        options = self.options
        self.rng = np.random.default_rng(options.seed)
        names = options.objects
        if names is None:  # every movable object, unless the camera is being localised
            movable = [
                n
                for n, e in kb.instances.items()
                if e.mobility == "movable" and not e.knowledge.visual.occluder_only
            ]
            names = [] if options.localize else movable
        for n in [*names, *options.localize]:
            kb.instance(n)
        if not names and not options.localize:
            raise UsageError("nothing to recognise", hint="name objects with --objects")
        self.targets = list(names)
        self.models: dict[str, ObjectModels] = {}
        for n in self.targets:
            self.models[n] = build_models(kb, n, options.overrides)
        for n in options.localize:  # --cues narrows the targets' cues, not the localiser's
            self.models[n] = build_models(kb, n)
        for n in options.localize:
            if kb.instance(n).mobility != "fixed":
                raise UsageError(
                    f"'{n}' is movable; self-localisation needs a fixed object",
                    hint="localise against a fixed instance such as a counter",
                )
        if options.init == "global":
            flat = [n for n in self.targets if kb.instance(n).knowledge.recognition.state != "6dof"]
            if flat:
                raise UsageError(
                    f"--init global is for 6dof objects; {', '.join(flat)} "
                    + ("is not" if len(flat) == 1 else "are not"),
                    key="--init",
                    hint="use --init auto, prior or uniform, or give the object state: 6dof",
                )
        self.particles: dict[str, Particles] = {}
        self._cloud_models: dict[str, CloudModel] = {}
        self._occluder_scene: tuple[dict[str, np.ndarray], RenderScene] | None = None
        self._planes: list[Plane] | None = None
        # (position [m], rotation [rad]): the camera's spread a failed localisation leaves
        self._camera_spread = (0.0, 0.0)

    def _fixed_planes(self) -> list[Plane]:
        """Every fixed instance's large flat faces, world frame (matched jointly)."""
        if self._planes is None:
            self._planes = landmark_planes(self.kb)
        return self._planes

    # -- helpers -------------------------------------------------------------------

    def _carried(self, name: str) -> Particles | None:
        """The particles carried over from the last frame (None: independent frames, or none)."""
        return self.particles.get(name) if self.options.frames != "independent" else None

    def _wants_global(self, name: str, ctx: FrameContext) -> bool:
        """Whether ``name`` is found by the global 6-DoF start in this frame."""
        return wants_global(self.kb, name, self.options, self.models[name], ctx)

    def _recognize_global(self, name: str, ctx: FrameContext) -> ObjectResult:
        """The global 6-DoF start (the ``recognize-scan`` pipeline on the frame's depth)."""
        stride = self.options.features.depth_stride or 1
        pts = depth_points_world(ctx, stride)
        if name not in self._cloud_models:
            mesh = self.kb.geometry(name).mesh
            self._cloud_models[name] = CloudModel.build(mesh, CloudOptions().gate)
        prior = self.options.priors.get(name, self.kb.instance(name).T_world_object)
        obj, cr = recognize_global(
            self.kb,
            name,
            self.models[name],
            self._cloud_models[name],
            ctx,
            pts,
            prior,
            self.options.features.voxel,
            self.rng,
        )
        self.particles[name] = cr.particles
        return obj

    def _occluders(
        self, exclude: set[str], camera: PinholeCamera, T_world_cam: np.ndarray
    ) -> np.ndarray | None:
        """(H, W) depth [m] of the known objects not in ``exclude`` (None: there are none)."""
        known = {n: e.T_world_object for n, e in self.kb.instances.items() if n not in exclude}
        if not known:
            return None
        if self._occluder_scene is None or set(self._occluder_scene[0]) != set(known):
            self._occluder_scene = (known, build_scene(self.kb, known))
        scene = self._occluder_scene[1]
        return depth_map(scene, camera, T_world_cam)

    def reset(self, seed: int | list[int]) -> None:
        """Forget every object's particles and reseed: the next frame is searched afresh."""
        self.particles.clear()
        self.rng = np.random.default_rng(seed)

    # -- one frame -----------------------------------------------------------------

    def process(self, frame: Frame) -> FrameResult:
        """Recognise the targets (and localise) in one frame."""
        t_frame = time.perf_counter()
        T_world_cam = camera_prior(frame, self.kb, self.options.robot, self.options.spot)
        if self.options.localize and any(self.options.camera_prior_error):
            T_world_cam = offset_camera(T_world_cam, self.options.camera_prior_error)
        # self-localisation fits planes to the measured points, with or without a shape cue
        use_points = bool(self.options.localize) or any(
            m.shape is not None for m in self.models.values()
        )
        features = extract_features(frame, self.options.features, use_points=use_points)
        feature_seconds = time.perf_counter() - t_frame
        # every point, those on other known objects too: their planes are matched jointly
        plane_points = filter_points(features.points, PLANE_POINTS)
        searched = set(self.targets) | set(self.options.localize)
        occ = self._occluders(searched, frame.camera, T_world_cam)
        voxel = self.options.features.voxel
        features = scoring_features(features, occ, frame.camera, voxel)
        ctx = FrameContext(features, frame.camera, T_world_cam, occ)
        result = FrameResult(
            frame.im_id, feature_seconds=feature_seconds, context=ctx, stamp=frame.stamp
        )
        self._camera_spread = (0.0, 0.0)
        for name in self.options.localize:
            obj, loc, T_objects = self._localize(name, ctx, frame, plane_points)
            result.objects.append(obj)
            result.localization.append(loc)
            # not confident: the objects are searched from the camera the depth's
            # planes imply (its height and tilt; halfway to the edges' where the two
            # disagree), over the spread the camera keeps
            T = loc.T_world_cam if loc.recognized else T_objects
            if not loc.recognized:
                self._camera_spread = camera_spread(loc)
            ctx = FrameContext(features, frame.camera, T, occ)
            result.context = ctx
        dense: list[FrameContext] = []  # dense stereo depth, made when first wanted
        for name in self.targets:
            result.objects.append(self._with_depth(name, ctx, frame, dense))
        result.particles = {k: v.copy() for k, v in self.particles.items()}
        result.T_world_cam, result.camera = ctx.T_world_cam, frame.camera
        result.seconds = time.perf_counter() - t_frame
        return result

    def _with_depth(
        self, name: str, ctx: FrameContext, frame: Frame, dense: list[FrameContext]
    ) -> ObjectResult:
        """One target, searched again on dense stereo depth when sparse leaves too few points.

        An estimate without depth under it even then is not confident
        (:mod:`kbtool.vision.depth_evidence`).  ``dense`` holds the frame's
        dense-depth context once made (shared by the targets).
        """
        carried = self.particles.get(name)
        obj = self._recognize(name, ctx, fixed=False)
        models = self.models[name]
        if models.shape is None:
            return obj

        def support(c: FrameContext, o: ObjectResult) -> int:
            pts = nearby_points(self.kb, name, models, c, False)
            return depth_support(o.T_world_object, models, c, pts)

        count = support(ctx, obj)
        params = self.options.features
        on_dense = ctx.features.dense
        if wants_dense(frame, ctx.features, params, count):
            if not dense:
                f = extract_features(frame, replace(params, stereo_dense=True))
                f = scoring_features(f, ctx.occluder_depth, frame.camera, params.voxel)
                dense.append(FrameContext(f, frame.camera, ctx.T_world_cam, ctx.occluder_depth))
            sparse_count = count
            self.particles.pop(name, None)  # the dense search starts as the sparse one did
            if carried is not None:
                self.particles[name] = carried
            obj = self._recognize(name, dense[0], fixed=False)
            count, on_dense = support(dense[0], obj), True
            note = f"dense stereo depth ({sparse_count} sparse points under the sparse estimate)"
            obj.reason = "; ".join(r for r in (obj.reason, note) if r) if not obj.recognized else ""
        # dense depth covers every surface: a hole under the estimate is missing
        # evidence (sparse corners are missing on any untextured surface)
        why = missing_depth(count) if on_dense else None
        if why is not None:
            obj.recognized = False
            obj.reason = "; ".join(r for r in (obj.reason, why) if r)
        return obj

    def _run(
        self, name: str, ctx: FrameContext, fixed: bool, carried: Particles | None = None
    ) -> tuple[Particles, Estimate, dict[str, float], Check]:
        """Run one object's filter (and its second-mode search); keeps its particles."""
        space, size = state_space(self.kb, name, fixed)
        models = self.models[name]
        prior = self.kb.instance(name).T_world_object
        depth = float(np.linalg.norm(prior[:3, 3] - ctx.T_world_cam[:3, 3]))
        pts = nearby_points(self.kb, name, self.models[name], ctx, fixed)
        scored = filter_points(pts) if fixed else pts  # the localiser refines on all

        def loglik(T: np.ndarray) -> np.ndarray:
            lls = cue_log_likelihoods(T, models, ctx, depth, scored)
            return np.sum(list(lls.values()), axis=0)

        settings = filter_settings(self.kb, name, self.options.iterations)
        widen = (0.0, 0.0) if fixed else self._camera_spread  # the camera's own doubt
        fresh = initial_particles(self.kb, name, space, size, self.options, self.rng, widen)
        if carried is None:
            p = fresh
        else:  # carry over, re-spread a little and re-inject fresh particles
            p = carried.copy()
            p.log_weights[:] = 0.0
            k = max(1, p.n // 10)
            idx = self.rng.choice(p.n, k, replace=False)
            p.positions[idx], p.quats[idx] = fresh.positions[idx], fresh.quats[idx]
        p, est = run_filter(p, space, loglik, settings, self.rng)
        if carried is not None:
            # the rivals are sought among a fresh start's hypotheses, as in an
            # independent frame: the carried particles crowd round the carried mode
            # and would leave the second-mode check nothing else to find
            est.initial_positions, est.initial_quats = fresh.positions, fresh.quats
            est.initial_log_likelihood = loglik(fresh.matrices())

        def cues_at(T: np.ndarray) -> dict[str, float]:
            lls = cue_log_likelihoods(T[None], models, ctx, depth, scored)
            return {k: float(np.exp(v[0])) for k, v in lls.items()}

        best_T = p.matrices()[est.best]
        best_ll = float(loglik(best_T[None])[0])
        # on a surface, another hypothesis is another object once their footprints
        # clear each other (the bounding sphere also counts the height)
        planar = space.kind in ("xy", "xy_yaw") and models.footprint_radius > 0
        sep = separation(models.footprint_radius if planar else models.radius)
        other: SecondMode | None = second_mode(est, space, loglik, settings, sep, self.rng)
        if other is not None and other.log_likelihood > best_ll:
            # the main filter settled on a lesser mode: the other one is the estimate
            # (its rivals still sought over the main filter's first measurement)
            p, est, best_ll = other.particles, adopt(other, est), other.log_likelihood
            best_T = p.matrices()[est.best]
            other = second_mode(est, space, loglik, settings, sep, self.rng)
        self.particles[name] = p
        check = Check(best_ll, other, None, pts, loglik)
        if other is not None:
            T_other = other.particles.matrices()[other.estimate.best]
            check.second_cues = cues_at(T_other)
            check.contrasts = rival_contrasts(models, ctx, depth, scored, best_T, T_other)
            if not fixed:  # started round a prior: its posterior is likelihood x prior
                check.log_prior_ratio = rival_log_prior(
                    self.kb, name, size, self.options, space.kind, widen, T_other, best_T
                )
        return p, est, cues_at(best_T), check

    def _recognize(self, name: str, ctx: FrameContext, fixed: bool) -> ObjectResult:
        """One target in one frame; a carried posterior is checked against a fresh search."""
        carried = self._carried(name)
        if carried is None or fixed:
            return self._search(name, ctx, fixed, None)
        obj = self._search(name, ctx, fixed, carried)
        kept = self.particles[name]
        # the fresh evidence: the same frame searched as an independent frame
        self.particles.pop(name)
        fresh = self._search(name, ctx, fixed, None)
        rec = self.kb.instance(name).knowledge.recognition
        lost = tracking_lost(
            obj.T_world_object,
            fresh.T_world_object,
            rec.state,
            None if rec.symmetry.type == "none" else rec.symmetry,
            max(3 * rec.confidence.max_std_position, 0.02),
            max(3 * rec.confidence.max_std_rotation, 0.3),
        )
        if lost is not None:  # keep the fresh search's particles and answer
            fresh.recognized = False
            fresh.reason = "; ".join(r for r in (lost, fresh.reason) if r)
            return fresh
        self.particles[name] = kept
        if not fresh.recognized:  # carry-over never makes a frame surer than its evidence
            obj.recognized = False
            obj.reason = "; ".join(r for r in (obj.reason, f"fresh search: {fresh.reason}") if r)
        return obj

    def _search(
        self, name: str, ctx: FrameContext, fixed: bool, carried: Particles | None
    ) -> ObjectResult:
        """One search for one object: the global start, or the particle filter."""
        t0 = time.perf_counter()
        if carried is None and not fixed and self._wants_global(name, ctx):
            return self._doubted(self._recognize_global(name, ctx), ctx)
        _, est, cues, check = self._run(name, ctx, fixed, carried)
        obj = object_result(
            name, self.kb.instance(name).knowledge, ctx, est, cues, check, t0, est.T_world_object
        )
        return obj if fixed else self._doubted(obj, ctx)

    def _doubted(self, obj: ObjectResult, ctx: FrameContext) -> ObjectResult:
        """``obj`` judged with the camera's own spread too (:func:`.object_verdict.with_camera`)."""
        conf = self.kb.instance(obj.instance).knowledge.recognition.confidence
        return with_camera(obj, conf.max_std_position, self._camera_spread, ctx.T_world_cam)

    def _localize(
        self, name: str, ctx: FrameContext, frame: Frame, plane_points: np.ndarray
    ) -> tuple[ObjectResult, Localization, np.ndarray]:
        """Localise the camera against fixed ``name`` (:mod:`kbtool.vision.camera_localization`).

        Returns:
            The landmark's result, the localisation, and the (4, 4) camera
            ``T_world_cam`` [m] the objects are searched from when it is not
            confident (:func:`.camera_localization.objects_camera`).
        """
        t0 = time.perf_counter()
        ctx = with_depth_edges(ctx, self.options.features)  # outlines that need no light
        entry = self.kb.instance(name)
        known, rec = entry.T_world_object, entry.knowledge.recognition
        T_prior = ctx.T_world_cam
        spread = (rec.spread.position, rec.spread.rotation)
        ctx, planes = with_plane_correction(
            ctx, plane_points, self._fixed_planes(), spread, self.rng
        )
        _, est, cues, check = self._run(name, ctx, True, self._carried(name))
        starts = [est.T_world_object]
        if check.second is not None:
            starts.append(check.second.T_world_object)
        corr = correct_camera(
            self.kb, name, self.models[name], ctx, starts, check.points, check.log_likelihood
        )
        limits = confident_limits(
            (rec.confidence.max_std_position, rec.confidence.max_std_rotation), spread
        )
        corr = plane_check(corr, ctx.T_world_cam, planes, limits)
        T_objects = objects_camera(corr.T_world_cam, ctx.T_world_cam, planes)
        obj = object_result(name, entry.knowledge, ctx, est, cues, check, t0, known)
        obj = landmark_verdict(obj, corr, ctx, self.models[name].radius)
        T_base_cam = head_camera(self.options.robot)
        loc = localization(name, obj.recognized, obj.reason, corr, T_prior, frame, T_base_cam)
        return obj, loc, T_objects


__all__ = [
    "FrameResult",
    "Localization",
    "ObjectResult",
    "RecognitionOptions",
    "Recognizer",
    "offset_camera",
]
