using ClumsyCore;
namespace Clumsy.Sim.Missions;

/// <summary>
/// A parsed and checked mission: the simulated world (vehicle, start pose, obstacles with their
/// appear and disappear times) and the rows of actions to run on <c>SimpleAgvInterface.Queue</c>.
/// </summary>
/// <param name="Source">The file it came from (a path, or the embedded default mission's name).</param>
/// <param name="Name">The mission's name.</param>
/// <param name="Description">What the mission shows, or null.</param>
/// <param name="Vehicle">The simulated vehicle's options, start pose included.</param>
/// <param name="Obstacles">The obstacles and when they are in the world.</param>
/// <param name="TimeLimitMs">Mission time after which the queue is stopped, ms.</param>
/// <param name="Rows">The rows, in order; never empty.</param>
internal sealed record Mission(
    string Source,
    string Name,
    string? Description,
    SimulatedVehicleOptions Vehicle,
    IReadOnlyList<ObstacleSpec> Obstacles,
    double TimeLimitMs,
    IReadOnlyList<RowSpec> Rows)
{
    /// <summary>Every action of every row, with its row.</summary>
    public IEnumerable<(RowSpec Row, ActionSpec Action)> AllActions =>
        Rows.SelectMany(r => r.Actions.Select(a => (r, a)));
}

/// <summary>An obstacle and the mission time span it is in the world.</summary>
/// <param name="Obstacle">The obstacle.</param>
/// <param name="AppearAtMs">When it appears, ms from the mission start (0: from the start).</param>
/// <param name="DisappearAtMs">When it is taken away, ms from the mission start, or null to stay.</param>
internal sealed record ObstacleSpec(Obstacle Obstacle, double AppearAtMs, double? DisappearAtMs);

/// <summary>One queue row.</summary>
/// <param name="Index">Its position, 0-based.</param>
/// <param name="Name">Its name.</param>
/// <param name="Actions">Its actions, in order; never empty.</param>
internal sealed record RowSpec(int Index, string Name, IReadOnlyList<ActionSpec> Actions);

/// <summary>One action of a row: a movement, run as one (or, with recovery, several) DriveTasks.</summary>
/// <param name="Index">Its position in the row, 0-based.</param>
/// <param name="Name">Its name for the progress display and the summary.</param>
/// <param name="Until">Stop conditions polled beside the movement (<c>DoUntil</c>), in order; ids 1, 2, ….</param>
internal abstract record ActionSpec(int Index, string Name, IReadOnlyList<ConditionSpec> Until)
{
    /// <summary>The action's type as written in the file.</summary>
    public abstract string Type { get; }
}

/// <summary>
/// <c>line</c>: <c>SteeringLineFollowing</c> from src to dst. Tuning values left null take the
/// movement's defaults.
/// </summary>
internal sealed record LineAction(
    int Index,
    string Name,
    IReadOnlyList<ConditionSpec> Until,
    double SrcX,
    double SrcY,
    double DstX,
    double DstY,
    double BaseSpeed,
    double? Acceleration,
    double? Deceleration,
    double? Lookahead,
    double? MaxSteer,
    double? GoalTolerance,
    double? CreepSpeed,
    double? Wheelbase,
    ObstacleRecovery? OnObstacle)
    : ActionSpec(Index, Name, Until)
{
    /// <inheritdoc/>
    public override string Type => "line";
}

/// <summary>
/// <c>path</c>: <c>SteeringPathFollowing</c> along lines, arcs and NURBS curves. Tuning values left
/// null take the movement's defaults.
/// </summary>
internal sealed record PathAction(
    int Index,
    string Name,
    IReadOnlyList<ConditionSpec> Until,
    AgvPath Path,
    double BaseSpeed,
    double? Acceleration,
    double? Deceleration,
    double? LateralAcceleration,
    double? Lookahead,
    double? MaxSteer,
    double? GoalTolerance,
    double? CreepSpeed)
    : ActionSpec(Index, Name, Until)
{
    /// <inheritdoc/>
    public override string Type => "path";
}

/// <summary>What a <c>line</c> does when its obstacle condition stops it: wait until clear, then (optionally) drive on to dst.</summary>
/// <param name="WaitClear">The wait (a <c>WaitForClearance</c>).</param>
/// <param name="Resume">Whether to re-plan the rest of the segment from the vehicle's pose to dst afterwards.</param>
/// <param name="MaxStops">How many obstacle stops the action recovers from before it fails.</param>
internal sealed record ObstacleRecovery(WaitClearAction WaitClear, bool Resume, int MaxStops);

/// <summary><c>steer</c>: <c>SteerTo</c>, turning the wheel with the vehicle standing.</summary>
internal sealed record SteerAction(int Index, string Name, IReadOnlyList<ConditionSpec> Until, double Angle, double? Tolerance, double? Timeout)
    : ActionSpec(Index, Name, Until)
{
    /// <inheritdoc/>
    public override string Type => "steer";
}

/// <summary><c>wait</c>: <c>TimedWait</c>, standing still for a duration.</summary>
internal sealed record WaitAction(int Index, string Name, IReadOnlyList<ConditionSpec> Until, double Duration)
    : ActionSpec(Index, Name, Until)
{
    /// <inheritdoc/>
    public override string Type => "wait";
}

/// <summary><c>waitClear</c>: <c>WaitForClearance</c>, standing still until the way ahead has been clear for a while.</summary>
internal sealed record WaitClearAction(
    int Index,
    string Name,
    IReadOnlyList<ConditionSpec> Until,
    double DistClear,
    double? HoldTime,
    double? StaleAfter,
    double? Timeout)
    : ActionSpec(Index, Name, Until)
{
    /// <inheritdoc/>
    public override string Type => "waitClear";
}

/// <summary><c>stall</c> (a test action): drives, then blocks inside <c>MoveNext()</c>, which the watchdog must catch.</summary>
internal sealed record StallAction(int Index, string Name, IReadOnlyList<ConditionSpec> Until, double Speed, double After, double Duration)
    : ActionSpec(Index, Name, Until)
{
    /// <inheritdoc/>
    public override string Type => "stall";
}

/// <summary><c>fail</c> (a test action): drives (or stands), then throws.</summary>
internal sealed record FailAction(int Index, string Name, IReadOnlyList<ConditionSpec> Until, string Message, double Speed, double After)
    : ActionSpec(Index, Name, Until)
{
    /// <inheritdoc/>
    public override string Type => "fail";
}

/// <summary>A stop condition attached to a movement.</summary>
/// <param name="Index">Its position in <c>until</c>, 0-based; its DoUntil id is <c>Index + 1</c>.</param>
/// <param name="Fail">Whether the action fails (the rest of the row is skipped) when it fires, instead of ending.</param>
internal abstract record ConditionSpec(int Index, bool Fail)
{
    /// <summary>The condition's type as written in the file.</summary>
    public abstract string Type { get; }

    /// <summary>The id <c>DoUntil</c> gives it, and <c>stopped_reason</c> reports when it fires.</summary>
    public int Id => Index + 1;
}

/// <summary>
/// <c>obstacle</c>: <c>ObstacleCloseCheck</c> with a fixed <paramref name="DistThres"/>; without one, a
/// <c>ProtectiveFieldCheck</c> whose threshold grows with speed (<paramref name="Margin"/>,
/// <paramref name="Deceleration"/>: its parameters, else its defaults and the vehicle's braking limit).
/// <paramref name="Implicit"/>: not in the file, added by the loader to a line or path action that names
/// no obstacle condition, so that no built-in movement drives blind; it fails the action.
/// </summary>
internal sealed record ObstacleCondition(
    int Index,
    bool Fail,
    double? DistThres,
    double? StaleAfter,
    double? Margin = null,
    double? Deceleration = null,
    bool Implicit = false) : ConditionSpec(Index, Fail)
{
    /// <inheritdoc/>
    public override string Type => "obstacle";
}

/// <summary><c>timeout</c>: <see cref="TimeoutCheck"/>.</summary>
internal sealed record TimeoutCondition(int Index, bool Fail, double Ms) : ConditionSpec(Index, Fail)
{
    /// <inheritdoc/>
    public override string Type => "timeout";
}
