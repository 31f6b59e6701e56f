"""Exploration leaves: choose a frontier, plan to it, blacklist what failed, and the
"no frontier left?" condition. The decisions are `mapping.exploration`'s."""

from __future__ import annotations

import numpy as np
import py_trees
from py_trees.common import Access, Status

from behaviours import keys
from behaviours.board import robot_trail, squeezing
from behaviours.robot_behaviour import RobotBehaviour
from mapping.costmap import CostMap
from mapping.errors import NoFrontierError, NoPathError
from mapping.exploration import ExplorationParams, build_costmap_of, choose_goal, plan_to
from mapping.frontiers import Blacklist
from mapping.occupancy import OccupancyGrid

NO_FRONTIERS = "no_frontiers"
ALL_BLACKLISTED = "all_blacklisted"


def _blacklist(bb: py_trees.blackboard.Client) -> Blacklist:
    if bb.exists(keys.EXPLORE_BLACKLIST):
        return bb.get(keys.EXPLORE_BLACKLIST)
    return Blacklist()


class SelectFrontier(RobotBehaviour):
    """Pick the next frontier goal with the configured strategy.

    Blackboard: reads MAP_OCCUPANCY, ROBOT_POSE, ROBOT_PATH (the trail: when no frontier is
    reachable on the inflated map, the margins are waived along it), EXPLORE_BLACKLIST,
    MAP_SEMANTIC (the places observed, never chosen again), EXPLORE_GOAL (for hysteresis);
    writes EXPLORE_GOAL (ScoredFrontier or None), EXPLORE_COSTMAP (the cost map of the
    choice, for PlanPath), EXPLORE_SQUEEZE (whether the goal is reachable only along the
    trail) and EXPLORE_EXHAUSTED ("" while frontiers remain, else "no_frontiers" or
    "all_blacklisted"). SUCCESS with a goal, FAILURE when none is left.
    Instant (one tick). After a FAILURE it fails again at once, leaving the blackboard as it
    is, until `reselect_after_s` [s] have passed on the backend clock: the tree asks on every
    tick while it returns to the start, a selection is a pass over the whole map (0.4 s on
    office_a's), and the map changes little in a few seconds.
    """

    def __init__(
        self,
        name: str = "Select frontier",
        params: ExplorationParams | None = None,
        reselect_after_s: float = 5.0,
    ):
        super().__init__(name)
        self.params = params or ExplorationParams()
        self.reselect_after_s = reselect_after_s
        self.bb = self.attach_blackboard_client(name=name)
        for key in (
            keys.MAP_OCCUPANCY,
            keys.ROBOT_POSE,
            keys.ROBOT_PATH,
            keys.EXPLORE_BLACKLIST,
            keys.MAP_SEMANTIC,
        ):
            self.bb.register_key(key=key, access=Access.READ)
        for key in (
            keys.EXPLORE_GOAL,
            keys.EXPLORE_COSTMAP,
            keys.EXPLORE_SQUEEZE,
            keys.EXPLORE_EXHAUSTED,
        ):
            self.bb.register_key(key=key, access=Access.WRITE)
        self._failed_at_s: float | None = None

    def update(self) -> Status:
        now = self.robot.clock.now_s()
        if self._failed_at_s is not None and now - self._failed_at_s < self.reselect_after_s:
            return Status.FAILURE  # the feedback and the blackboard still say why
        self._failed_at_s = None
        grid = self.bb.get(keys.MAP_OCCUPANCY)
        pose = self.bb.get(keys.ROBOT_POSE)
        previous = self.bb.get(keys.EXPLORE_GOAL) if self.bb.exists(keys.EXPLORE_GOAL) else None
        current_xy = previous.frontier.goal_xy_m if previous is not None else None
        semantic = self.bb.get(keys.MAP_SEMANTIC) if self.bb.exists(keys.MAP_SEMANTIC) else None
        visited = tuple((o.pose.x_m, o.pose.y_m) for o in semantic.observations) if semantic else ()
        try:
            choice = choose_goal(
                grid,
                pose,
                _blacklist(self.bb),
                now,
                self.params,
                current_xy,
                visited,
                robot_trail(self.bb),
            )
        except NoFrontierError as err:
            reason = (
                NO_FRONTIERS
                if str(err).startswith("no reachable") or "observed" in str(err)
                else ALL_BLACKLISTED
            )
            if str(err) == "no frontier left to explore":
                reason = NO_FRONTIERS
            self.bb.set(keys.EXPLORE_GOAL, None)
            self.bb.set(keys.EXPLORE_SQUEEZE, False)
            self.bb.set(keys.EXPLORE_EXHAUSTED, reason)
            self.feedback_message = str(err)
            self._failed_at_s = now
            return Status.FAILURE
        chosen = choice.chosen
        self.bb.set(keys.EXPLORE_GOAL, chosen)
        self.bb.set(keys.EXPLORE_COSTMAP, (grid, grid.revision, choice.costmap))
        self.bb.set(keys.EXPLORE_SQUEEZE, choice.squeeze)
        self.bb.set(keys.EXPLORE_EXHAUSTED, "")
        gx, gy = chosen.frontier.goal_xy_m
        self.feedback_message = (
            f"goal ({gx:.2f}, {gy:.2f}) of {len(choice.candidates)}, "
            f"cost {chosen.path_cost_m:.1f} m, gain {chosen.gain_m2:.1f} m²"
            + (", only along the trail" if choice.squeeze else "")
        )
        return Status.SUCCESS


class PlanPath(RobotBehaviour):
    """A* from the robot to a target on the current map.

    Blackboard: reads MAP_OCCUPANCY, ROBOT_POSE and the target — EXPLORE_GOAL's goal, or
    MISSION_START when `to_start` — and EXPLORE_SQUEEZE with ROBOT_PATH; writes EXPLORE_PATH
    ((N, 2) [m]), and EXPLORE_SQUEEZE when `to_start`. SUCCESS with a path, FAILURE
    (NoPathError's message as feedback) when there is none. Instant. Plans on the cost map the
    goal was chosen on (EXPLORE_COSTMAP) while the grid has not changed since (the same tick),
    else on a new one, with the margins waived along the trail when the goal was chosen so
    (EXPLORE_SQUEEZE). The start lies on the robot's trail, so when it cannot be reached with
    the margins, the robot goes back the way it came: the path is planned with the margins
    waived along the trail and EXPLORE_SQUEEZE is set for the drive.
    """

    def __init__(
        self,
        name: str = "Plan A* path",
        params: ExplorationParams | None = None,
        to_start: bool = False,
    ):
        super().__init__(name)
        self.params = params or ExplorationParams()
        self.to_start = to_start
        self.bb = self.attach_blackboard_client(name=name)
        target = keys.MISSION_START if to_start else keys.EXPLORE_GOAL
        for key in (
            keys.MAP_OCCUPANCY,
            keys.ROBOT_POSE,
            keys.ROBOT_PATH,
            target,
            keys.EXPLORE_COSTMAP,
        ):
            self.bb.register_key(key=key, access=Access.READ)
        self.bb.register_key(key=keys.EXPLORE_PATH, access=Access.WRITE)
        squeeze_access = Access.WRITE if to_start else Access.READ
        self.bb.register_key(key=keys.EXPLORE_SQUEEZE, access=squeeze_access)

    def update(self) -> Status:
        grid = self.bb.get(keys.MAP_OCCUPANCY)
        pose = self.bb.get(keys.ROBOT_POSE)
        if self.to_start:
            start = self.bb.get(keys.MISSION_START)
            target = (start.x_m, start.y_m)
        else:
            target = self.bb.get(keys.EXPLORE_GOAL).frontier.goal_xy_m
        along_trail = False
        try:
            path = plan_to(self._costmap(grid), pose, target)
        except NoPathError as err:
            trail = robot_trail(self.bb)
            if not self.to_start or trail is None:
                self.feedback_message = str(err)
                return Status.FAILURE
            try:
                path = plan_to(build_costmap_of(grid, self.params, trail), pose, target)
            except NoPathError:
                self.feedback_message = str(err)
                return Status.FAILURE
            along_trail = True
        if self.to_start:
            self.bb.set(keys.EXPLORE_SQUEEZE, along_trail)
        self.bb.set(keys.EXPLORE_PATH, np.asarray(path.points_m))
        self.feedback_message = f"{path.length_m:.1f} m, {len(path.points_m)} waypoints" + (
            " along the trail" if along_trail else ""
        )
        return Status.SUCCESS

    def _costmap(self, grid: OccupancyGrid) -> CostMap:
        if self.bb.exists(keys.EXPLORE_COSTMAP):
            chosen_on, revision, costmap = self.bb.get(keys.EXPLORE_COSTMAP)
            if (
                chosen_on is grid
                and revision == grid.revision
                and costmap.params == self.params.costmap
            ):
                return costmap
        squeeze = not self.to_start and squeezing(self.bb)
        return build_costmap_of(grid, self.params, robot_trail(self.bb) if squeeze else None)


class BlacklistGoal(RobotBehaviour):
    """Add the current goal to EXPLORE_BLACKLIST (with the backend time) and clear
    EXPLORE_GOAL. Reads EXPLORE_GOAL; writes EXPLORE_BLACKLIST, EXPLORE_GOAL. SUCCESS."""

    def __init__(self, name: str = "Blacklist goal") -> None:
        super().__init__(name)
        self.bb = self.attach_blackboard_client(name=name)
        for key in (keys.EXPLORE_GOAL, keys.EXPLORE_BLACKLIST):
            self.bb.register_key(key=key, access=Access.WRITE)

    def update(self) -> Status:
        goal = self.bb.get(keys.EXPLORE_GOAL) if self.bb.exists(keys.EXPLORE_GOAL) else None
        if goal is None:
            self.feedback_message = "no goal to blacklist"
            return Status.SUCCESS
        xy = goal.frontier.goal_xy_m
        self.bb.set(keys.EXPLORE_BLACKLIST, _blacklist(self.bb).add(xy, self.robot.clock.now_s()))
        self.bb.set(keys.EXPLORE_GOAL, None)
        self.feedback_message = f"blacklisted ({xy[0]:.2f}, {xy[1]:.2f})"
        return Status.SUCCESS


class NoFrontierLeft(py_trees.behaviour.Behaviour):
    """Condition "No frontier left?": SUCCESS when the last selection found none
    (EXPLORE_EXHAUSTED set), else FAILURE. Reads EXPLORE_EXHAUSTED."""

    def __init__(self, name: str = "No frontier left?") -> None:
        super().__init__(name)
        self.bb = self.attach_blackboard_client(name=name)
        self.bb.register_key(key=keys.EXPLORE_EXHAUSTED, access=Access.READ)

    def update(self) -> Status:
        reason = (
            self.bb.get(keys.EXPLORE_EXHAUSTED) if self.bb.exists(keys.EXPLORE_EXHAUSTED) else ""
        )
        self.feedback_message = reason or "frontiers remain"
        return Status.SUCCESS if reason else Status.FAILURE


class GoalReached(py_trees.behaviour.Behaviour):
    """After arriving: clear EXPLORE_GOAL (writes it), so the next choice starts afresh. SUCCESS."""

    def __init__(self, name: str = "Goal reached") -> None:
        super().__init__(name)
        self.bb = self.attach_blackboard_client(name=name)
        self.bb.register_key(key=keys.EXPLORE_GOAL, access=Access.WRITE)

    def update(self) -> Status:
        self.bb.set(keys.EXPLORE_GOAL, None)
        self.feedback_message = "goal reached"
        return Status.SUCCESS
