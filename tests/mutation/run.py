#!/usr/bin/env python3
"""Mutation check of the estimator's tests (make mutation-check) and of the farm's tests.

Copies the source tree to a scratch folder once, then for each mutation of the chosen suite — a
known bias, a reverted fix or a broken farm property, written as an exact text replacement in
one source file — builds the test program there, runs that suite's tests and records which fail.
A mutation that no test catches is a hole in the suite: the script exits 1 and says which. A farm
mutation also names the test meant to catch it, and it counts only if that test is among the
failures. Nothing here touches the product's code in the repository; there are no mutation hooks
in it.

Usage: tests/mutation/run.py [--suite estimator|farm] [--work DIR] [--only NAME ...] [--jobs N]
"""
import argparse
import os
import re
import shutil
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

TESTS = ":".join([
    "ShadowLayers.*", "Kinds/Identity.*", "Kinds/IdentityCasterEvents.*", "ShadowControls.*", "ShadingNormals.*",
    "InvalidSamples.*", "ScatteredAov.*", "MeshBoundedMedium.*", "Furnace.*",
    "SingleScattering.*", "Transmittance.*", "*Bsdf*", "ChromaticMedia.*", "EmissiveMedia.*",
    "AlphaCutouts.*", "AreaLight.*", "EmptySpace.*", "DenseDensity.*", "SparseMajorants.*",
    "MotionBlur.*", "LightSelection.*", "LightSelectionRender.*",
])

PT = "core/integrator/path_tracer.cpp"
NE = "core/integrator/next_event.cpp"
BSDF = "core/materials/bsdf.cpp"
# (name, what it breaks, file, text, replacement)
MUTATIONS = [
    ('ggx-sample-weight-g1', "a rough conductor's sample weight uses the wrong masking term", BSDF,
     '        out->weight = conductor_eval(m, wo, wi) * (wi.z / pdf);\n',
     '        out->weight = conductor_eval(m, wo, wi) * (wi.z / pdf) * (1 + 0.05f * wi.z);\n'),
    ('ggx-pdf-not-jacobian', "GGX reflection's pdf forgets part of the half-vector Jacobian", 'core/materials/lobes.cpp',
     '    return mf::pdf_visible(wo, h, a) / (4 * std::fabs(dot(wo, h)));\n',
     '    return mf::pdf_visible(wo, h, a) / (4 * std::fabs(wo.z));\n'),
    ('skip-weight+5%', "the skipped branch's weight 1/p is 5% too large (choose)", PT,
     '            s_.beta /= p;\n',
     '            s_.beta /= p / 1.05f;\n'),
    ('skip-weight-5%', "the skipped branch's weight 1/p is 5% too small (choose)", PT,
     '            s_.beta /= p;\n',
     '            s_.beta /= p / 0.95f;\n'),
    ('interact-weight+5%', "the interacted branch's weight 1/(1-p) is 5% too large (choose)", PT,
     '        s_.cs.interacted |= 1u << c;\n        s_.beta /= 1 - p;\n',
     '        s_.cs.interacted |= 1u << c;\n        s_.beta /= (1 - p) / 1.05f;\n'),
    ('light-first-skip-weight+5%', "light first: the skip branch's weight 1/p is 5% too large", PT,
     '            s_.beta = beta_event / p;\n',
     '            s_.beta = beta_event / p * 1.05f;\n'),
    ('light-first-skip-keeps-albedo', "light first: a medium's skip branch keeps the albedo", PT,
     '            s_.beta = beta_event / p;\n',
     '            s_.beta = s_.beta / p;\n'),
    ('light-first-interact-weight-5%', "light first: the interact continuation's 1/(1-p) is 5% too small", PT,
     '            return true;\n        }\n        s_.beta /= 1 - p;\n',
     '            return true;\n        }\n        s_.beta /= (1 - p) / 0.95f;\n'),
    ('light-first-light-weighted', "light first: the event's light also gets 1/(1-p)", PT,
     '        const Rgb beta_event = s_.beta;\n        auto skip_after_light',
     '        if (events_.deferred() >= 0) s_.beta /= 1 - layers_.skip_probability[events_.deferred()];\n        const Rgb beta_event = s_.beta;\n        auto skip_after_light'),
    ('split-branch-weight+5%', "split: the skip branch's weight is 5% too large", PT,
     '        b.cs.skipped |= 1u << c;\n',
     '        b.cs.skipped |= 1u << c;\n        b.beta *= 1.05f;\n'),
    ('split-branch-still-interacted', 'split: the skip branch keeps the caster INTERACTED', PT,
     '        b.cs.interacted &= ~(1u << c);\n',
     ''),
    ('split-branch-keeps-medium', 'split: the skip branch still tracks the skipped medium', PT,
     's_.ignored_media | pt_.caster_media_of_[c]',
     's_.ignored_media'),
    ('loss-factor-dropped', 'w_C forgets the factor alpha_c of partial casters outside C', NE,
     ': sr.partial_alpha[i];\n',
     ': Rgb(1.0f);\n'),
    ('mutual-layers-x1.05', 'layers of two or more casters are 5% too bright', NE,
     '        if (!is_black(w)) out.push_back({mask, value * w, interacted, split});',
     '        if (std::popcount(mask) > 1) w *= 1.05f;\n        if (!is_black(w)) out.push_back({mask, value * w, interacted, split});'),
    ('skipped-caster-light-kept', 'light sampled on a skipped caster still counts', NE,
     '    if (cs.skipped >> c & 1) return false;\n',
     ''),
    ('emitter-self-crossing', "a caster's own light is not blocked by the caster's other parts", NE,
     '    if (!emitter_caster(light, req.cs, &emitter)) return;\n    scs.interacted |= emitter;\n',
     '    if (!emitter_caster(light, req.cs, &emitter)) return;\n'),
    ('shading-normal-rule-nee-only', 'BSDF sampling ignores the geometric side (light sampling keeps it)', PT,
     '        if (!scattering.sides_agree(wi, bs.wi)) return Next::End;\n',
     ''),
    ('skip-counts-as-bounce', 'a skipped surface event counts towards max_depth', PT,
     '        // Pass through: not a bounce, and MIS still refers to the last real vertex.\n',
     '        if (++s_.depth > settings_.max_depth) return Next::End;\n'),
    ('pre-catcher-scatter-not-recorded', 'scattering on a caster before the first catcher is missing from the scattered AOV', PT,
     '        if (!tracking_ && c >= 0) s_.cs.met |= 1u << c;\n',
     ''),
    ('nan-samples-counted', "dropped NaN/inf samples still count in their pixel's mean", 'core/film/frame_buffer.cpp',
     '        counts_[size_t(y) * width_ + x] -= d.count;\n',
     ''),
    ('mesh-parity-any-facing', 'coincident crossings of opposite facing are merged (parity flips)', 'core/media/homogeneous_medium.cpp',
     '            if (hits[j].front == hits[i].front) duplicate = true;\n',
     '            duplicate = true;\n'),
    ('kulla-conty-lobe-dropped', 'rough reflection loses the energy of multiple scattering', BSDF,
     '    if (ms > 0) f += lobes::ms_fresnel(conductor_fresnel_average(m), m.roughness) * ms;\n',
     '    (void)ms;\n'),
    ('rough-glass-uncompensated', 'rough glass is not divided by its albedo', 'core/materials/lobes.cpp',
     '    return 1 / std::max(kMinAlbedo, energy::dielectric_albedo(mu_o, roughness, eta));\n',
     '    return 1 + 0 * std::max(kMinAlbedo, energy::dielectric_albedo(mu_o, roughness, eta));\n'),
    ('spectral-factor-ignored', "chromatic tracking's per-channel factor is not applied", PT,
     '        s_.beta *= s_.spectral.factor;\n',
     '        s_.beta *= Rgb(1.0f);\n'),
    ('caster-emission-in-its-layer', "an emissive caster medium's light goes to its own layer", PT,
     '                ctx_.out.push_back({s_.cs.skipped, v, s_.cs.interacted | s_.cs.met | own,\n',
     '                ctx_.out.push_back({s_.cs.skipped | own, v, s_.cs.interacted | s_.cs.met,\n'),
    ('black-loses-coverage', '--black makes a cut-out solid', 'core/scene/scene_loader.cpp',
     '            black.alpha = scene_->materials[o.material].alpha;\n',
     '            black.alpha = 1;\n'),
    ('shadow-ray-aimed-parallel', 'the shadow ray leaves the offset origin parallel to the sample', NE,
     '        if (dist > 0) dir = to / dist;\n',
     '        if (dist > 0) dir = ls.wi;\n'),
    ('ratio-tracking-biased', "ratio tracking's transmittance slightly too high", 'core/media/tracking.cpp',
     '                const float residual = std::max(med.sigma_t(ray.at(t), ray.time) - minor, 0.0f);\n',
     '                const float residual = std::max(0.97f * med.sigma_t(ray.at(t), ray.time) - minor, 0.0f);\n'),
    ('residual-control-depth+5%', "residual ratio tracking: the control's optical depth 5% too large", 'core/media/tracking.cpp',
     '    if (tau_c > 0) tr *= control(tau_c);\n',
     '    if (tau_c > 0) tr *= control(1.05 * tau_c);\n'),
    ('minorant-too-high', "a VDB's minorants 10% above the least density they bound", 'core/media/vdb_medium.cpp',
     '        for (float& m : *v) m *= scale;\n',
     '        for (float& m : *v) m *= scale * 1.1f;\n'),
    ('every-light-pmf-half', 'every-light sampling: MIS takes the probability 1 for 1/2', 'core/lights/light_sampler.cpp',
     '    if (mode_ == LightSelection::All) return 1;\n',
     '    if (mode_ == LightSelection::All) return 0.5f;\n'),
    ('roulette-survivor-weight+5%', "Russian roulette's survivors weigh 5% too much", PT,
     '        s_.beta /= 1 - q;\n',
     '        s_.beta /= (1 - q) / 1.05f;\n'),
    ('empty-skip-one-cell-too-far', 'empty-space skipping leaves a cube one cell wider than is empty', 'core/media/vdb_medium.cpp',
     '        if (const int r = int(reach(cell)) - 1; r > 0) {\n',
     '        if (const int r = int(reach(cell)); r > 0) {\n'),
    ('dense-density-stencil-shift', 'the dense density copy reads its stencil one voxel off in z', 'core/media/vdb_medium.cpp',
     '            v[i] = d[size_t(i >> 2) * sx + size_t(i >> 1 & 1) * sy + (i & 1)];\n',
     '            v[i] = d[size_t(i >> 2) * sx + size_t(i >> 1 & 1) * sy + (i & 1) + 1];\n'),
    ('moving-emitter-frame-area', "a moving emitter's light sample takes the frame's area", 'core/lights/light.cpp',
     '            out->pdf = moving_area_density(light, tri, v) * d2 / cos_l;\n',
     '            out->pdf = d2 / (cos_l * light.area);\n'),
    ('moving-emitter-hit-frame-area', "a ray meeting a moving emitter is weighted with the frame's area", 'core/lights/light.cpp',
     '        return known ? moving_area_density(light, size_t(triangle), v) * d2 / cos_l : 0;\n',
     '        return d2 / (cos_l * light.area);\n'),
    ('deforming-shading-normal-frame', "a deforming mesh is shaded with the frame's normals", PT,
     '        if (obj.mesh->deforms()) {\n',
     '        if (false) {\n'),
    ('tree-sample-pmf+5%', "the light tree's sampled light reports a 5% larger probability", 'core/lights/light_sampler.cpp',
     '    *pmf = prob;\n',
     '    *pmf = prob * 1.05f;\n'),
    ('tree-mis-pmf-at-hit', "a BSDF-sampled hit on an area light weighs MIS with the tree's probability at the hit instead of at the shading point", PT,
     '                    area_light_pdf(light, s_.prev_p, p, n, seg.hit.primitive, s_.ray.time) *\n                    scene_.light_sampler.pmf(s_.prev_p, obj.area_light));\n',
     '                    area_light_pdf(light, s_.prev_p, p, n, seg.hit.primitive, s_.ray.time) *\n                    scene_.light_sampler.pmf(p, obj.area_light));\n'),
    ('velocity-one-step', 'velocity blur advects by the velocity at the lookup point alone', 'core/media/vdb_medium.cpp',
     '        return step(step(p));\n',
     '        return step(p);\n'),
]

# The farm's tests (in-process coordinator and real processes on loopback).
FARM_TESTS = ":".join([
    "Farm*.*", "ShortLeases.*", "FaultLimits.*", "WithTokens.*", "SmallOutputDisk.*",
    "WithMetrics.*", "SharedRoots.*", "Table/StoreTransitions.*", "StoreTransitionsAcrossEvents.*",
])

STORE = "coordinator/store_transitions.cpp"
STORE_DB = "coordinator/store_db.cpp"
WORKER = "worker/worker.cpp"
WORKER_SERVICE = "coordinator/worker_service.cpp"
REL = "FarmReliability."
TABLE = "Table/StoreTransitions.LandWhereTheDiagramSaysOrAreRefusedWithTheirReason/"
# (name, what it breaks, file, text, replacement, the tests meant to catch it)
FARM_MUTATIONS = [
    ("restart-requeues-finished-tiles", "a restarted coordinator queues finished tiles again", STORE_DB,
     "    if (!has_host) db_.exec(\"ALTER TABLE workers ADD COLUMN host TEXT NOT NULL DEFAULT ''\");\n}\n",
     "    if (!has_host) db_.exec(\"ALTER TABLE workers ADD COLUMN host TEXT NOT NULL DEFAULT ''\");\n"
     "    db_.exec(\"UPDATE tasks SET state = 0, spool = '' WHERE state = 2; \"\n"
     "             \"UPDATE frames SET tasks_done = 0\");\n}\n",
     [REL + "ACoordinatorKilledMidJobContinuesAndRendersNoFinishedTileAgain",
      "FarmFixture.ALeaseInFlightSurvivesACoordinatorRestartAndItsResultIsAccepted"]),
    ("restart-drops-leases", "a restarted coordinator forgets the leases in flight", STORE_DB,
     "    if (!has_host) db_.exec(\"ALTER TABLE workers ADD COLUMN host TEXT NOT NULL DEFAULT ''\");\n}\n",
     "    if (!has_host) db_.exec(\"ALTER TABLE workers ADD COLUMN host TEXT NOT NULL DEFAULT ''\");\n"
     "    db_.exec(\"UPDATE tasks SET state = 0, lease_id = '', worker_id = '' WHERE state = 1\");\n}\n",
     [REL + "ACoordinatorKilledMidJobContinuesAndRendersNoFinishedTileAgain",
      "FarmFixture.ALeaseInFlightSurvivesACoordinatorRestartAndItsResultIsAccepted"]),
    ("heartbeat-never-revokes", "a heartbeat never tells the worker its lease is gone (cancel)", STORE,
     "        if (db_.db().changes() == 0) {\n", "        if (false) {\n",
     [REL + "ACancelReachesTheRunningWorkerWithinAHeartbeat", TABLE + "HeartbeatAfterACancel"]),
    ("heartbeat-3x-slower", "the worker heartbeats every 3 periods: a cancel takes ~3 s", WORKER,
     "cv.wait_for(l, std::chrono::seconds(heartbeat_seconds_),",
     "cv.wait_for(l, std::chrono::seconds(3 * heartbeat_seconds_),",
     [REL + "ACancelReachesTheRunningWorkerWithinAHeartbeat"]),
    ("spool-kept-on-cancel", "a cancelled job's spooled tiles are never removed",
     "coordinator/coordinator.cpp",
     "        if (!state || *state == v1::JOB_CANCELLED) fs::remove_all(e.path(), ec);\n",
     "        if (!state) fs::remove_all(e.path(), ec);\n",
     [REL + "ACancelReachesTheRunningWorkerWithinAHeartbeat",
      "FaultLimits.CancellingAFailedJobDropsItsKeptTiles"]),
    ("cancel-ignores-failed-jobs", "cancelling a failed job leaves it failed, its tiles kept", STORE,
     "    if (state == v1::JOB_FAILED) {\n", "    if (false) {\n",
     ["FaultLimits.CancellingAFailedJobDropsItsKeptTiles"]),
    ("expired-leases-kept", "the sweeper never re-queues an expired lease", STORE,
     "\"WHERE t.state = {leased} AND t.deadline < ?\");",
     "\"WHERE t.state = {leased} AND t.deadline < ? - 1e9\");",
     [REL + "AWorkerKilledMidTileLosesItsLeaseAndTheFrameIsStillBitIdentical",
      TABLE + "ExpireAnOverdueLease"]),
    ("merge-before-every-tile", "a frame counts as written before all its tiles are done", STORE,
     "    if (done != total) {\n", "    if (false) {\n",
     [TABLE + "MergeAFrameWithOneOfTwoTiles"]),
    ("fail-by-anyone", "any worker may fail or release another's lease", STORE,
     "    if (!holder) {\n", "    if (false) {\n", [TABLE + "FailAnotherWorkerSLease"]),
    ("worker-trusts-blob-bytes", "the worker caches a fetched blob without checking its hash",
     "worker/asset_cache.cpp",
     "    if (!out.commit(sha, int64_t(size)))\n", "    if (!out.commit(\"\", int64_t(size)))\n",
     ["FarmFixture.AWorkerRefusesABlobWhoseBytesDoNotMatchItsHashAndCachesNothing"]),
    ("output-symlink-not-rechecked", "the merger writes a frame without checking the output path again",
     "coordinator/frame_merger.cpp",
     "    const std::filesystem::path out = path_inside(c_.options().output_root, rel, \"output\");\n",
     "    const std::filesystem::path out = std::filesystem::path(c_.options().output_root) / rel;\n",
     ["FarmFixture.AnOutputFolderSwappedForASymlinkFailsTheJobAndNothingIsWrittenThroughIt"]),
    ("one-spool-file-per-lease", "a duplicate upload overwrites the accepted copy in the spool",
     WORKER_SERVICE, "upload_suffix() + \".tile\";", "\"tile\";",
     ["FarmFixture.A1023LayerTileCrossesTheWireAndIsMerged"]),
    ("lease-not-long-polled", "a lease call with nothing to do answers at once", WORKER_SERVICE,
     "                if (lease || ctx->IsCancelled() || c_.stopping() ||\n",
     "                if (true || lease || ctx->IsCancelled() || c_.stopping() ||\n",
     ["FarmFixture.ALongPolledLeaseIsGrantedAsSoonAsAJobArrives"]),
    ("guard-lets-exceptions-escape", "a handler's exception leaves the RPC guard (no INTERNAL)",
     "coordinator/rpc_guard.h",
     "        log_warning(strprintf(\"%s failed: %s\", rpc, e.what()));\n"
     "        return grpc::Status(grpc::StatusCode::INTERNAL,\n"
     "                            bound_text(std::string(rpc) + \": \" + e.what()));\n",
     "        throw;\n",
     ["FarmFixture.AHandlersExceptionAnswersInternalAndTheCoordinatorKeepsServing"]),
    ("spp-bound-off-by-one", "spp = 2^20 exactly is refused", "core/job/job_spec.cpp",
     "spec.spp > (1 << 20))", "spec.spp >= (1 << 20))",
     ["FarmFixture.EachDocumentedBoundRefusesTheRequestJustOverItAndNamesTheField"]),
    ("name-length-bound-off-by-one", "a 1025-byte name is accepted", "core/scene/scene_assets.cpp",
     "    if (name.size() > 1024) return", "    if (name.size() > 1025) return",
     ["FarmFixture.EachDocumentedBoundRefusesTheRequestJustOverItAndNamesTheField"]),
    ("duplicates-counted-as-tiles", "/metrics counts a dropped duplicate as a completed tile",
     WORKER_SERVICE,
     "            if (o.accepted) {\n                c_.tile_seconds.observe(h.render_seconds());\n",
     "            {\n                c_.tile_seconds.observe(h.render_seconds());\n",
     ["WithMetrics.MetricsDescribeTheFarmAndCountAJobAsItRuns"]),
    ("kept-off-every-job", "a worker kept off one job gets no task of any job", STORE,
     "\"AND t.job_id NOT IN (SELECT f.job_id FROM job_worker_failures f JOIN workers w \"",
     "\"AND NOT EXISTS (SELECT f.job_id FROM job_worker_failures f JOIN workers w \"",
     ["FaultLimits.AWorkerKeptOffOneJobStillServesOtherJobs"]),
    ("max-tasks-ignored", "umbra-worker --max-tasks N keeps working after N tasks", WORKER,
     "        while (!stop_ && (o_.max_tasks == 0 || done < o_.max_tasks)) {\n",
     "        while (!stop_) {\n",
     ["FarmFixture.AWorkerWithMaxTasksLeavesAfterThatManyTasks"]),
    ("idle-exit-ignored", "umbra-worker --idle-exit S never leaves", WORKER,
     "            if (o_.idle_exit_seconds > 0 &&\n",
     "            if (false && o_.idle_exit_seconds > 0 &&\n",
     ["FarmFixture.AWorkerWithIdleExitLeavesOnlyOnceTheQueueStaysEmpty"]),
    ("shared-asset-symlink-unchecked", "a shared job's asset may be a symlink out of the shared root",
     "coordinator/submission_check.cpp",
     "                if (!is_inside(c.shared_root, a.path))\n", "                if (false)\n",
     ["SharedRoots.AJobInAnAllowedFolderIsReadInPlaceAndOnesLeadingOutAreRefused"]),
]

SUITES = {
    # (tests, mutations, gtest's brief output: failures only)
    "estimator": (TESTS, MUTATIONS, True),
    "farm": (FARM_TESTS, FARM_MUTATIONS, False),
}


def run(cmd, cwd=None, log=None, timeout=None):
    try:
        p = subprocess.run(cmd, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                           text=True, timeout=timeout)
    except subprocess.TimeoutExpired as e:
        out = e.stdout.decode(errors="replace") if isinstance(e.stdout, bytes) else (e.stdout or "")
        out += "\nmutation: timed out after %d s\n" % timeout
        if log:
            with open(log, "w") as f:
                f.write(out)
        return -1, out
    if log:
        with open(log, "w") as f:
            f.write(p.stdout)
    return p.returncode, p.stdout


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--work", default=os.environ.get("MUTATION_DIR", os.path.join(ROOT, "build-mutation")))
    ap.add_argument("--only", nargs="*")
    ap.add_argument("--jobs", default="2")
    ap.add_argument("--suite", choices=sorted(SUITES), default="estimator")
    a = ap.parse_args()
    tests, mutations, brief = SUITES[a.suite]
    # The copy sits at WORK/umbra with its build in WORK/umbra/build, as the repository's own
    # build/ does, so ccache (with CCACHE_BASEDIR) can share objects between the two.
    src = os.path.join(a.work, "umbra")
    build = os.path.join(src, "build")
    os.makedirs(os.path.join(a.work, "umbra"), exist_ok=True)
    # Refresh the copy's sources (its build folder stays, for incremental builds).
    for entry in os.listdir(ROOT):
        if entry in (".git", "out") or entry.startswith("build"):
            continue
        s, d = os.path.join(ROOT, entry), os.path.join(src, entry)
        if os.path.isdir(d) and not os.path.islink(d):
            shutil.rmtree(d)
        elif os.path.exists(d):
            os.remove(d)
        (shutil.copytree if os.path.isdir(s) else shutil.copy2)(s, d)
    # Files a mutation touched since the last build of unmutated sources (a run that was
    # interrupted): the copy above gave them back the repository's older mtime, so the build would
    # keep their mutated objects. A fresh mtime makes it compile them again.
    marker = os.path.join(a.work, "mutated-files")
    if os.path.exists(marker):
        for rel in open(marker).read().split():
            if os.path.exists(os.path.join(src, rel)):
                os.utime(os.path.join(src, rel))
    if not os.path.exists(os.path.join(build, "build.ninja")):
        code, out = run(["cmake", "-S", src, "-B", build, "-G", "Ninja",
                         "-DCMAKE_BUILD_TYPE=Release"])
        if code:
            sys.exit("mutation: configure failed\n" + out[-3000:])

    def build_and_test(tag):
        code, out = run(["cmake", "--build", build, "-j", a.jobs, "--target", "umbra_tests"],
                        log=os.path.join(a.work, tag + ".build.log"))
        if code:
            return None, "build failed (see %s.build.log)" % tag
        cmd = [os.path.join(build, "tests", "umbra_tests"), "--gtest_filter=" + tests]
        if brief:
            cmd.append("--gtest_brief=1")
        code, out = run(cmd, log=os.path.join(a.work, tag + ".test.log"), timeout=3600)
        # Test names have a dot ("Suite.Name"); gtest's summary line ("N tests, listed below")
        # does not.
        failed = set(re.findall(r"^\[  FAILED  \] ([^\s,]+\.[^\s,]+)", out, re.M))
        if code != 0 and not failed:
            # The program died (a crash, an abort, the timeout): the test it was running, if
            # gtest said which, is what caught the mutation.
            ended = set(re.findall(r"^\[ +(?:OK|FAILED|SKIPPED) +\] ([^\s,]+\.[^\s,]+)", out,
                                   re.M))
            running = [t for t in re.findall(r"^\[ RUN +\] ([^\s,]+\.[^\s,]+)", out, re.M)
                       if t not in ended]
            failed = {t + " (crashed)" for t in running} or {"(test program exit %d)" % code}
        return sorted(failed), None

    failed, err = build_and_test("baseline")
    if err is None and os.path.exists(marker):
        os.remove(marker)  # the build holds no mutated object any more
    if err or failed:
        sys.exit("mutation: the unmutated %s tests do not pass: %s"
                 % (a.suite, err or ", ".join(failed)))

    rows, survivors = [], []
    for mutation in mutations:
        name, what, path, old, new = mutation[:5]
        intended = mutation[5] if len(mutation) > 5 else None
        if old is None or (a.only and name not in a.only):
            continue
        full = os.path.join(src, path)
        pristine = open(full).read()
        if pristine.count(old) != 1:
            sys.exit("mutation %s: the text to replace occurs %d times in %s (update run.py)"
                     % (name, pristine.count(old), path))
        with open(marker, "a") as f:
            f.write(path + "\n")
        open(full, "w").write(pristine.replace(old, new))
        try:
            failed, err = build_and_test(name)
        finally:
            open(full, "w").write(pristine)
        if err:
            sys.exit("mutation %s: %s" % (name, err))
        caught = ", ".join("`%s`" % t.replace("LayerEqualsInclusionExclusionOfStandardRenders/", "")
                           for t in failed) or "**not caught**"
        if intended is None:
            if not failed:
                survivors.append(name)
            rows.append("| %s | %s | %s |" % (name, what, caught))
            print("mutation %-36s %s" % (name, "caught by %d tests" % len(failed) if failed else "NOT CAUGHT"),
                  flush=True)
            continue
        # Caught as intended: every test meant to catch it failed (a crash counts).
        missed = [t for t in intended if not any(f.split(" ")[0] == t for f in failed)]
        if missed:
            survivors.append(name)
        verdict = "yes" if not missed else "**no** (passed: %s)" % ", ".join("`%s`" % t for t in missed)
        rows.append("| %s | %s | %s | %s |" % (name, what, verdict, caught))
        print("mutation %-36s %s" % (name, "caught by %d tests%s" % (len(failed), "" if not missed else
                                    ", NOT by the intended one") if failed else "NOT CAUGHT"),
              flush=True)
    # Restore the build to the unmutated sources.
    code, _ = run(["cmake", "--build", build, "-j", a.jobs, "--target", "umbra_tests"])
    if code == 0 and os.path.exists(marker):
        os.remove(marker)
    if any(len(m) > 5 for m in mutations):
        print("\n| mutation | what it breaks | caught by the intended test | failing tests |\n"
              "|---|---|---|---|")
    else:
        print("\n| mutation | what it breaks | caught by |\n|---|---|---|")
    print("\n".join(rows))
    if survivors:
        print("\nmutation: not caught: " + ", ".join(survivors))
        sys.exit(1)


if __name__ == "__main__":
    main()
