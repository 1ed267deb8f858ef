"""The docking application (mpc3_c.docking): scenario checks, camera cone, routing, guidance
switching with hysteresis, the 6-DoF plant, closed-loop runs (docks; collides without keep-out;
the goal behind a face), a seeded campaign, dask against the process pool, and the CLI's errors.
The 500-run campaign is not here (make montecarlo)."""

import dataclasses
import json
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.spatial.transform import Rotation

from mpc3_c.docking import Mode, RunOptions, Scenario, ScenarioError, campaign_summary, route, run
from mpc3_c.docking.campaign import executor, run_campaign
from mpc3_c.docking.cli import main
from mpc3_c.docking.dynamics import Plant, attitude_torque, derivative, rk4, thruster_force
from mpc3_c.docking.geometry import Geometry, matrix, quaternion
from mpc3_c.docking.guidance import Guidance
from mpc3_c import scale_factor

PAPER = Scenario.bundled("paper")
TIMING = ("step_us_mean", "step_us_max")


def quat_z(deg):
    return quaternion(Rotation.from_euler("z", deg, degrees=True))


# ---- scenario ---------------------------------------------------------------------------------
def test_defaults_are_the_bundled_paper_scenario_with_the_papers_numbers():
    assert Scenario().to_dict() == PAPER.to_dict()
    lim, k = PAPER.limits, PAPER.keepout
    assert (lim.velocity, lim.velocity_softness, lim.force, lim.force_softness) == (0.02, 0.1, 0.010, 0.01)
    assert (k.threshold, k.activation_radius) == (1.5, 0.4)
    for name in ("two_chasers", "behind_face"):
        assert Scenario.bundled(name).name == name


@pytest.mark.parametrize("data,message", [
    ({"controler": {}}, "controler: unknown field"),
    ({"controller": {"horizon": 0.9}}, "controller.horizon: must be > control_period"),
    ({"chaser": {"mass": "heavy"}}, "chaser.mass: must be a number"),
    ({"chaser": {"mass": -1.0}}, "chaser.mass: must be > 0"),
    ({"agents": [{"position": [1.0, 2.0]}]}, "agents[0].position: must be a list of 3 numbers"),
    ({"agents": [{"port": "top"}]}, "agents[0].port: must be one of"),
    ({"agents": [{"attitude": [1, 1, 0, 0]}]}, "agents[0].attitude: must be a unit quaternion"),
    ({"agents": [{}, {}]}, "agents[1].port: each chaser needs its own target face"),
    ({"dynamics": {"substeps": 10}}, "dynamics.substeps: must be >= 20"),
    ({"controller": {"order": 11}}, "controller.order: must be <= 10"),
    ({"guidance": {"routing": "yes"}}, "guidance.routing: must be true or false"),
    ({"guidance": {"acquire_exit_radius": 0.01}}, "guidance.acquire_exit_radius: must be > acquire_radius"),
    ({"chaser": {"sensor_offset": [0.0, 0.05, 0.0]}}, "chaser.sensor_offset[1]: the sensor point must lie"),
])
def test_bad_scenario_fields_are_named(data, message):
    with pytest.raises(ScenarioError) as err:
        Scenario.from_dict(data)
    assert message in str(err.value)


def test_bad_scenario_files(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[keepout]\nthreshold = 0.5\n")
    with pytest.raises(ScenarioError, match=r"bad.toml: keepout.threshold: must be > 1"):
        Scenario.from_file(bad)
    broken = tmp_path / "broken.toml"
    broken.write_text("[keepout\n")
    with pytest.raises(ScenarioError, match="not valid TOML"):
        Scenario.from_file(broken)
    js = tmp_path / "s.json"
    js.write_text(json.dumps({"controller": {"order": 5}}))
    assert Scenario.from_file(js).controller.order == 5
    with pytest.raises(ScenarioError, match="no such scenario file"):
        Scenario.from_file(tmp_path / "missing.toml")
    inside = dataclasses.replace(PAPER.agents[0], position=(0.12, 0.0, 0.0))
    with pytest.raises(ScenarioError, match=r"agents\[0\].position: the chaser starts in contact"):
        run(PAPER.replace(agents=[inside]), 0, 0)


# ---- geometry: ports and camera cone ------------------------------------------------------
def test_port_and_docked_pose():
    geo = Geometry(PAPER)
    port = geo.ports["+x"]
    assert np.allclose(port.position, [0.1, 0, 0]) and np.allclose(port.axis, [1, 0, 0])
    R = matrix(port.attitude)
    assert np.allclose(R @ [1, 0, 0], [-1, 0, 0])  # the chaser's port faces the target's
    com = port.com_at(0.0)
    assert np.allclose(geo.chaser_port(com, R), port.position)
    errors = geo.port_errors(port, com, np.zeros(3), port.attitude, np.zeros(3))
    assert errors == pytest.approx({"gap": 0, "lateral": 0, "speed": 0, "attitude_deg": 0}, abs=1e-12)


def test_fov_cone_contains_the_port_only_inside_the_half_angle():
    geo = Geometry(PAPER)
    port = geo.ports["+x"]
    com = np.array([0.4, 0.03, -0.02])
    q = quat_z(170.0)
    R = matrix(q)
    camera, boresight = geo.chaser_port(com, R), R @ [1.0, 0.0, 0.0]
    perp = np.cross(boresight, [0.3, -0.2, 1.0])
    perp /= np.linalg.norm(perp)
    half = PAPER.chaser.fov_half_angle_deg
    for deg, inside in ((0.0, True), (half - 0.1, True), (half + 0.1, False), (90.0, False), (170.0, False)):
        a = math.radians(deg)
        point = camera + 0.3 * (math.cos(a) * boresight + math.sin(a) * perp)
        assert math.degrees(geo.line_of_sight_angle(com, R, point)) == pytest.approx(deg, abs=1e-9)
        assert geo.in_fov(com, R, point) is inside, deg
    a = math.radians(0.9 * half)  # inside the cone, not inside the 0.8 x half-angle entry cone
    point = camera + 0.3 * (math.cos(a) * boresight + math.sin(a) * perp)
    assert geo.in_fov(com, R, point) and not geo.in_fov(com, R, point, PAPER.guidance.fov_enter_fraction)
    # The camera sits on the body, so turning the chaser moves it: the pointing attitude accounts
    # for that and puts the port on the boresight from an off-axis position.
    off = port.com_at(0.2) + np.array([0.0, 0.08, -0.05])
    assert geo.line_of_sight_angle(off, matrix(geo.pointing_attitude(off, port)), port.position) < 1e-9


# ---- routing ------------------------------------------------------------------------------
def _segment_distance(a, b, c):
    t = np.clip(np.dot(c - a, b - a) / np.dot(b - a, b - a), 0, 1)
    return np.linalg.norm(a + t * (b - a) - c)


def test_route_runs_along_a_tangent_on_the_goal_side_and_keeps_its_side():
    c, radius, lead = np.zeros(3), 0.2, 0.1
    goal = np.array([0.35, 0.0, 0.0])
    clear = np.array([0.3, 0.5, 0.0])
    carrot, side = route(clear, goal, c, radius, lead, None)
    assert carrot is goal and side is None
    p = np.array([-0.9, 0.12, 0.06])
    carrot, side = route(p, goal, c, radius, lead, None)
    assert _segment_distance(p, carrot, c) == pytest.approx(radius)  # touches the sphere only
    leg = math.sqrt(p @ p - radius ** 2)
    assert np.linalg.norm(carrot - p) == pytest.approx(leg + lead)  # lead beyond the tangent point
    assert carrot[1] > 0 and abs(np.dot(carrot, side)) < 1e-12  # the start's side, in the plane
    assert np.dot(np.cross(p - c, carrot - c), side) > 0
    # On the sphere the carrot still points ahead (no stop), inside it too.
    on = radius * (1 + 1e-12) * np.array([-0.6, 0.8, 0.0])
    ahead, _ = route(on, goal, c, radius, lead, None)
    assert np.linalg.norm(ahead - on) == pytest.approx(lead, abs=1e-6) and ahead[0] > on[0]
    inside, _ = route(0.5 * on, goal, c, radius, lead, None)
    assert np.linalg.norm(inside - c) == pytest.approx(radius)
    assert math.acos(np.dot(inside, on) / radius / np.linalg.norm(on)) == pytest.approx(lead / radius)
    # Straight behind: a deterministic side, then kept although noise tilts the plane the other way.
    behind = np.array([-0.8, 0.0, 0.0])
    carrot1, side1 = route(behind, goal, c, radius, lead, None)
    assert carrot1 is not goal and np.array_equal(route(behind, goal, c, radius, lead, None)[1], side1)
    flip = -np.sign(np.dot(carrot1, np.cross(side1, [-1.0, 0, 0])))  # a tilt towards the other side
    tilted = behind + 1e-4 * flip * np.cross(side1, [-1.0, 0, 0])
    carrot2, side2 = route(tilted, goal, c, radius, lead, side1)
    assert np.array_equal(side2, side1) and np.dot(carrot2, carrot1) > 0.9 * np.dot(carrot1, carrot1)
    # A general convex region through its reach: a sphere's gives the closed form.
    numeric, _ = route(p, goal, c, radius, lead, None, reach=lambda e: radius)
    assert np.allclose(numeric, carrot, atol=2e-3)


def test_route_round_the_keepout_region_touches_it_only_at_the_tangent_point():
    geo = Geometry(PAPER)
    guidance = Guidance(PAPER, geo, geo.ports["+x"])
    clearance = PAPER.guidance.routing_clearance
    goal = geo.sensor_goal(guidance.acquisition_com, geo.ports["+x"].attitude)

    def s_at(point):
        return scale_factor(geo.chaser, (point, geo.ports["+x"].attitude), geo.target,
                            (geo.target_position, geo.target_attitude)).s

    def carrot_from(p):
        return route(p, goal, geo.target_position, PAPER.guidance.routing_radius, 0.1, None,
                     guidance._reach)[0]

    for p in (np.array([-0.8, 0.01, -0.02]), np.array([-0.4, -0.25, 0.3]), np.array([-0.45, 0.25, 0.1])):
        assert s_at(p) > clearance
        carrot = carrot_from(p)
        along = [s_at(p + t * (carrot - p)) for t in np.linspace(0.0, 1.0, 201)]
        assert min(along) == pytest.approx(clearance, abs=0.02)  # tangent: touches, does not enter
        assert s_at(carrot) >= clearance - 1e-9
    # Inside the region (where plain keep-out stalled, behind the -x face): out to its boundary.
    inside = np.array([-0.276, -0.143, 0.218])
    assert s_at(inside) < clearance
    assert s_at(carrot_from(inside)) == pytest.approx(clearance, rel=1e-9)
    # Routing ends only once the straight line to A clears the region, not just the small sphere.
    above = np.array([0.13, 0.0, 0.25])  # over the top face, A straight ahead and down
    assert carrot_from(above) is not goal
    assert route(above, goal, geo.target_position, PAPER.guidance.routing_radius, 0.1, None)[0] is goal


# ---- guidance switching -------------------------------------------------------------------
class _Flight:
    """Feeds one Guidance synthetic true states every 0.5 s."""

    def __init__(self, scenario=PAPER):
        self.geo = Geometry(scenario)
        self.port = self.geo.ports["+x"]
        self.g = Guidance(scenario, self.geo, self.port)
        self.t = 0.0

    def at(self, com, q=None, v=(0, 0, 0), omega=(0, 0, 0), seconds=0.5):
        q = self.port.attitude if q is None else q
        com, v, omega = np.asarray(com, float), np.asarray(v, float), np.asarray(omega, float)
        cmd = None
        for _ in range(int(round(seconds / 0.5))):
            cmd = self.g.update(self.t, com, v, q, omega, self.geo.sensor_goal(com, q))
            self.t += 0.5
        return cmd


def test_guidance_modes_switch_with_dwell_and_hysteresis():
    f = _Flight()
    g = PAPER.guidance
    A = f.port.com_at(g.standoff)
    far = np.array([-0.9, 0.12, 0.06])
    cmd = f.at(far)
    assert cmd.mode is Mode.APPROACH and cmd.routed and cmd.keepout_target
    # Within acquire_radius of A, but not before min_mode_time in APPROACH.
    f2 = _Flight()
    assert f2.at(A + [0.01, 0, 0]).mode is Mode.APPROACH
    assert f2.at(A + [0.01, 0, 0], seconds=g.min_mode_time).mode is Mode.ACQUISITION
    f.at(far, seconds=5)
    assert f.at(A + [0.0, 0.04, 0.0]).mode is Mode.ACQUISITION
    # Hysteresis: 8 cm from A is outside the entry radius (5 cm) but inside the exit radius (12 cm).
    f.at(A + [0.0, 0.08, 0.0], seconds=5)
    assert f.g.mode is Mode.ACQUISITION
    assert f.at(A + [0.0, 0.13, 0.0], seconds=g.min_mode_time).mode is Mode.APPROACH
    f.at(A, seconds=g.min_mode_time + 0.5)
    assert f.g.mode is Mode.ACQUISITION and f.g.aligned_since is not None
    # Aligned, but interrupted before the dwell: the dwell restarts.
    f.at(A, q=quat_z(180 + 0.9 * PAPER.chaser.fov_half_angle_deg))  # in the cone, not within 0.8
    assert f.g.aligned_since is None
    f.at(A, seconds=g.dwell - 0.5)
    assert f.g.mode is Mode.ACQUISITION
    f.at(A, v=(0.004, 0, 0))  # too fast: no docking
    assert f.g.mode is Mode.ACQUISITION
    cmd = f.at(A, seconds=g.dwell + 0.5)
    assert cmd.mode is Mode.DOCKING and not cmd.keepout_target and cmd.speed == g.docking_speed
    # In DOCKING a lateral offset between the entry (2 cm) and abort (3 cm) bounds is tolerated.
    f.at(A + [-0.05, 0.025, 0], seconds=g.min_mode_time + 1)
    assert f.g.mode is Mode.DOCKING
    f.at(A + [-0.05, 0.035, 0])
    assert f.g.mode is Mode.ACQUISITION
    reasons = [(e["from"], e["to"]) for e in f.g.log]
    assert reasons == [("approach", "acquisition"), ("acquisition", "approach"), ("approach", "acquisition"),
                       ("acquisition", "docking"), ("docking", "acquisition")]
    assert all(e["reason"] for e in f.g.log)


def test_docking_aborts_when_the_port_leaves_the_cone_and_captures_only_in_tolerance():
    f = _Flight()
    A = f.port.com_at(PAPER.guidance.standoff)
    f.at(A, seconds=3)
    f.at(A, seconds=PAPER.guidance.dwell + 3)
    assert f.g.mode is Mode.DOCKING
    good = {"gap": 0.005, "lateral": 0.002, "speed": 0.001, "attitude_deg": 1.0}
    assert not f.g.capture(f.t, dict(good, speed=0.006))
    assert not f.g.capture(f.t, dict(good, attitude_deg=6.0))
    f.at(A, q=quat_z(180 + 1.2 * PAPER.chaser.fov_half_angle_deg), seconds=PAPER.guidance.min_mode_time)
    assert f.g.mode is Mode.ACQUISITION and "camera cone" in f.g.log[-1]["reason"]
    assert not f.g.capture(f.t, good)  # the latch works only in DOCKING
    f.at(A, seconds=PAPER.guidance.dwell + 3)
    assert f.g.capture(f.t, good) and f.g.mode is Mode.DOCKED


# ---- dynamics -----------------------------------------------------------------------------
def test_rk4_against_scipy_for_a_tumbling_thrusting_body():
    inertia = np.array([2.0e-3, 2.6e-3, 1.6e-3])
    x0 = np.concatenate([[0.1, -0.2, 0.3], [0.01, 0.0, -0.005], quat_z(30), [0.05, -0.2, 0.1]])
    force, torque = np.array([0.004, -0.002, 0.001]), np.array([1e-5, 0.0, -2e-5])
    x, h = x0.copy(), 0.025
    for _ in range(400):
        x = rk4(x, h, force, torque, 1.2, inertia, 0.0)
    ref = solve_ivp(lambda t, y: derivative(y, force, torque, 1.2, inertia, 0.0), (0, 10.0), x0,
                    rtol=1e-11, atol=1e-13).y[:, -1]
    ref[6:10] /= np.linalg.norm(ref[6:10])
    assert np.max(np.abs(x - ref)) < 1e-8
    # Torque-free: the angular momentum is constant in the world frame.
    y = x0.copy()
    L0 = matrix(y[6:10]) @ (inertia * y[10:13])
    for _ in range(400):
        y = rk4(y, h, np.zeros(3), np.zeros(3), 1.2, inertia, 0.0)
    assert np.allclose(matrix(y[6:10]) @ (inertia * y[10:13]), L0, rtol=0, atol=1e-10)


def test_hcw_free_drift_matches_the_clohessy_wiltshire_solution():
    n = 0.0011  # rad/s, LEO
    x0, y0, z0, vx, vy, vz = 0.3, -0.5, 0.2, 0.001, -0.002, 0.0005
    state = np.concatenate([[x0, y0, z0, vx, vy, vz], [1, 0, 0, 0], np.zeros(3)])
    t = 600.0
    for _ in range(1200):
        state = rk4(state, 0.5, np.zeros(3), np.zeros(3), 1.2, np.full(3, 2e-3), n)
    s, c = math.sin(n * t), math.cos(n * t)
    x = (4 - 3 * c) * x0 + s / n * vx + 2 / n * (1 - c) * vy
    y = 6 * (s - n * t) * x0 + y0 - 2 / n * (1 - c) * vx + (4 * s - 3 * n * t) / n * vy
    z = z0 * c + vz / n * s
    assert np.allclose(state[:3], [x, y, z], atol=1e-9)


def test_thrusters_saturate_per_body_axis_and_the_attitude_pd_settles_within_its_torque():
    q = quat_z(90)  # body x = world y
    fb = thruster_force(q, np.array([0.0, 0.02, 0.003]), 0.012)
    assert np.allclose(fb, [0.012, 0.0, 0.003])
    d = PAPER.dynamics
    tau = attitude_torque(np.array([1.0, 0, 0, 0]), np.zeros(3), quat_z(180), d.attitude_kp, d.attitude_kd, d.torque_max)
    assert np.max(np.abs(tau)) <= d.torque_max
    # The shorter way round: -170 deg and +190 deg ask for the same torque.
    a = attitude_torque(np.array([1.0, 0, 0, 0]), np.zeros(3), quat_z(-170), 1e-4, 0, 1.0)
    b = attitude_torque(np.array([1.0, 0, 0, 0]), np.zeros(3), quat_z(190), 1e-4, 0, 1.0)
    assert np.allclose(a, b) and a[2] < 0
    quiet = PAPER.replace(dynamics=dataclasses.replace(d, velocity_noise=0.0, angular_velocity_noise=0.0))
    plant = Plant(quiet, 0, np.random.default_rng(0))
    goal = quat_z(180)
    for _ in range(int(60 / plant.h)):
        plant.substep(np.zeros(3), goal)
    assert math.degrees(Rotation.from_quat(plant.q, scalar_first=True).inv().__mul__(
        Rotation.from_quat(goal, scalar_first=True)).magnitude()) < 1.0


def test_process_noise_is_the_runs_own_and_has_the_documented_size():
    a = Plant(PAPER, 0, np.random.default_rng(5))
    b = Plant(PAPER, 0, np.random.default_rng(5))
    goal = PAPER.agents[0].attitude
    dv = []
    for _ in range(4000):
        v0 = a.v.copy()
        a.substep(np.zeros(3), goal)
        b.substep(np.zeros(3), goal)
        dv.append(a.v - v0)
    assert np.array_equal(a.x, b.x)
    sigma = np.std(np.array(dv)) / math.sqrt(a.h)
    assert sigma == pytest.approx(PAPER.dynamics.velocity_noise, rel=0.05)


# ---- closed loop --------------------------------------------------------------------------
def _strip_timing(summary):
    """A run summary without the wall-clock fields (the only ones that differ between processes)."""
    out = json.loads(json.dumps(summary))
    for agent in out["agents"]:
        for key in TIMING:
            agent["controller"].pop(key)
    return out


@pytest.fixture(scope="module")
def paper_run():
    return run(PAPER, 0, 0, RunOptions(trace=True))


def test_paper_run_docks_through_the_three_modes(paper_run):
    s = paper_run.summary
    assert s["outcome"] == "docked", s["reason"]
    agent = s["agents"][0]
    path = [e["to"] for e in agent["mode_log"]]
    assert path[0] == "acquisition" and path[-2:] == ["docking", "docked"]
    g = PAPER.guidance
    cap = agent["capture"]
    assert cap["gap"] <= g.capture_gap and cap["lateral"] <= g.capture_lateral
    assert cap["speed"] <= g.capture_speed and cap["attitude_deg"] <= g.capture_attitude_deg
    # Keep-out held s near s_thr while it was on; contact never happened.
    assert s["min_s_keepout_phase"]["chaser0-target"] >= 1.3
    assert s["min_s"]["chaser0-target"] >= 1.0
    # The straight path to A crosses the target: the approach was routed.
    tr = paper_run.trace
    assert len(tr["t"]) == PAPER.dynamics.substeps * len(tr["agents"][0]["t_cmd"])  # the fine grid
    assert np.all(np.diff(tr["t"]) > 0)
    com = tr["agents"][0]["com"]
    assert np.max(np.abs(com[:, 1:]), axis=1)[np.abs(com[:, 0]) < 0.15].min() > 0.1  # went round
    lim = agent["limits"]
    assert lim["force_delivered_excess"] <= 1e-12 + PAPER.dynamics.thrust_max - PAPER.limits.force
    assert 0 < lim["delta_v"] < 0.4


def test_without_keepout_the_same_flight_collides():
    s = run(PAPER, 0, 0, RunOptions(keepout=False)).summary
    assert s["outcome"] == "collision" and s["min_s"]["chaser0-target"] < 1.0
    assert not s["keepout"]
    # Flown on through the contact, the overlap goes deep: this is no graze.
    through = run(PAPER, 0, 0, RunOptions(keepout=False, stop_at_contact=False)).summary
    assert through["outcome"] == "collision" and "flown on through it" in through["reason"]
    assert through["min_s"]["chaser0-target"] < 0.85


def test_goal_behind_a_face_stalls_without_routing_and_docks_with_it():
    scene = Scenario.bundled("behind_face")
    straight = scene.replace(duration=120.0, guidance=dataclasses.replace(scene.guidance, routing=False))
    stalled = run(straight, 0, 0, RunOptions(trace=True))
    assert stalled.summary["outcome"] == "timeout"
    com = stalled.trace["agents"][0]["com"]
    assert com[-1, 0] < -0.1 and stalled.summary["min_s"]["chaser0-target"] >= 1.3  # safe but short
    routed = run(scene, 0, 0).summary
    assert routed["outcome"] == "docked", routed["reason"]


# ---- campaigns ----------------------------------------------------------------------------
def test_seeded_campaign_summary_and_runs_reproducible_alone():
    with executor(2) as (pool, where):
        results = run_campaign(PAPER, 5, 11, RunOptions(), pool, progress=False)
    assert "process pool" in where
    summaries = [r.summary for r in results]
    assert [s["index"] for s in summaries] == list(range(5))
    assert results[0].trace is not None and results[1].trace is None
    figures = campaign_summary(summaries)
    assert figures["runs"] == 5 and figures["docked"] == 5 and figures["runs_with_s_below_1"] == 0
    assert figures["min_s"]["chaser0-target"]["min"] >= 1.0
    assert figures["iterations_max"] >= 1 and figures["step_us_max"] > 0
    # Different runs see different noise ...
    assert len({s["agents"][0]["time_to_dock"] for s in summaries}) > 1
    # ... and run 3 is the same flown alone, in this process.
    alone = run(PAPER, 11, 3)
    assert _strip_timing(alone.summary) == _strip_timing(summaries[3])
    assert np.array_equal(alone.s_min["chaser0-target"], results[3].s_min["chaser0-target"])


def test_dask_local_cluster_gives_the_process_pool_results_bit_for_bit():
    pytest.importorskip("distributed")
    outcomes = {}
    for name, address in (("pool", None), ("dask", "local")):
        with executor(2, address) as (pool, where):
            outcomes[name] = run_campaign(PAPER, 3, 4, RunOptions(), pool, progress=False, trace_first=False)
        assert ("dask" in where) == (address is not None)
    for a, b in zip(outcomes["pool"], outcomes["dask"]):
        assert _strip_timing(a.summary) == _strip_timing(b.summary)
        for pair in a.s_min:
            assert np.array_equal(a.s_min[pair], b.s_min[pair])


# ---- command line -------------------------------------------------------------------------
@pytest.mark.parametrize("argv,message", [
    (["--runs", "0"], "--runs must be >= 1"),
    (["--runs", "many"], "--runs must be an integer"),
    (["--seed", "-1"], "--seed must be >= 0"),
    (["--workers", "0"], "--workers must be >= 1"),
    (["--agents", "3"], "invalid choice"),
    (["--scenario", "nowhere.toml"], "--scenario: nowhere.toml: no such scenario file"),
    (["--scenario", "paper", "--agents", "2"], "--agents 2: scenario 'paper' defines 1 chaser"),
    (["--bogus"], "unrecognized arguments"),
    (["--dask", "nonsense"], "--dask must be 'local' or a scheduler address"),
])
def test_cli_rejects_bad_arguments(argv, message, capsys):
    with pytest.raises(SystemExit) as exit_:
        main(argv)
    assert exit_.value.code == 2
    assert message in capsys.readouterr().err


def test_cli_names_the_bad_field_of_a_scenario_file(tmp_path, capsys):
    bad = tmp_path / "s.toml"
    bad.write_text("[guidance]\nstandoff = -0.2\n")
    with pytest.raises(SystemExit):
        main(["--scenario", str(bad)])
    assert "guidance.standoff: must be > 0, got -0.2" in capsys.readouterr().err


def test_cli_run_writes_json_plots_and_the_summary_table(tmp_path, capsys):
    out = tmp_path / "o"
    assert main(["--runs", "2", "--seed", "3", "--workers", "2", "--out", str(out), "--quiet"]) == 0
    text = capsys.readouterr().out
    assert "docked            2/2" in text and "runs with s < 1   0" in text
    campaign = json.loads((out / "summary.json").read_text())
    assert campaign["summary"]["runs"] == 2 and campaign["seed"] == 3
    run1 = json.loads((out / "runs" / "run_0001.json").read_text())
    assert _strip_timing(run1) == _strip_timing(run(PAPER, 3, 1).summary)
    for name in ("trajectory.png", "states.png", "s_campaign.png"):
        assert (out / name).stat().st_size > 10_000


def test_two_chasers_dock_on_two_faces_without_touching_each_other():
    s = run(Scenario.bundled("two_chasers"), 0, 0).summary
    assert s["outcome"] == "docked", s["reason"]
    assert [a["port"] for a in s["agents"]] == ["+x", "+y"] and all(a["docked"] for a in s["agents"])
    assert set(s["min_s"]) == {"chaser0-target", "chaser1-target", "chaser0-chaser1"}
    assert min(s["min_s"].values()) >= 1.0
    assert s["min_s"]["chaser0-chaser1"] >= 1.3


def test_hcw_option_docks_in_circular_leo():
    leo = PAPER.replace(dynamics=dataclasses.replace(PAPER.dynamics, mean_motion=0.00113))
    s = run(leo, 0, 0).summary
    assert s["outcome"] == "docked", s["reason"]
    assert s["min_s_keepout_phase"]["chaser0-target"] >= 1.3


def test_failed_solver_steps_coast_and_end_the_run_when_they_persist(monkeypatch):
    from mpc3_c import Status, StepResult
    from mpc3_c.docking import control

    real = control.Mpc.step

    def failing(self, position, velocity, goal, attitude, obstacles):
        if len(self.iterations) < 20:  # fly normally first
            return real(self, position, velocity, goal, attitude, obstacles)
        self.iterations.append(0)
        self.step_seconds.append(0.0)
        self.failures += 1
        self.has_plan = False
        return StepResult(Status.ITERATION_LIMIT, np.zeros(3), 1000, np.full((3, 5), np.nan), math.nan)

    monkeypatch.setattr(control.Mpc, "step", failing)
    s = run(PAPER, 0, 0, RunOptions(trace=True))
    assert s.summary["outcome"] == "solver failure"
    limit = PAPER.controller.max_consecutive_failures
    assert s.summary["agents"][0]["controller"]["solver_failures"] == limit
    assert s.summary["t_end"] == pytest.approx((20 + limit - 1) * PAPER.controller.control_period)
    assert np.all(s.trace["agents"][0]["force_cmd"][20:] == 0.0)  # it coasted
