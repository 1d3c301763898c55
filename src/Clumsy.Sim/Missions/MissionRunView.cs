using System.Globalization;
using ClumsyCore;

namespace Clumsy.Sim.Missions;

/// <summary>What a <see cref="MissionObserver"/> sees of a running mission: live views, read from any thread.</summary>
/// <remarks>Thread-safe: every member may be read from any thread while the run goes on and after it.</remarks>
public sealed class MissionRunView
{
    private readonly MissionExecutor _executor;

    internal MissionRunView(Mission mission, SimulatedVehicle vehicle, SimpleAgvInterface queue, MissionExecutor executor, long startTimestamp)
    {
        _executor = executor;
        MissionName = mission.Name;
        Vehicle = vehicle;
        Queue = queue;
        StartTimestamp = startTimestamp;
        var plans = new List<MissionPlannedPath>();
        foreach ((RowSpec row, ActionSpec action) in mission.AllActions)
        {
            AgvPath? path = action switch
            {
                LineAction l => new AgvPath(PathSegment.Line(l.SrcX, l.SrcY, l.DstX, l.DstY)),
                PathAction p => p.Path,
                _ => null,
            };
            if (path is not null)
            {
                plans.Add(new MissionPlannedPath(row.Index, action.Index, path));
            }
        }

        PlannedPaths = plans;
        Obstacles = [.. mission.Obstacles.Select(o => new MissionObstacle(
            o.Obstacle,
            TimeSpan.FromMilliseconds(o.AppearAtMs),
            o.DisappearAtMs is double d ? TimeSpan.FromMilliseconds(d) : null))];
    }

    /// <summary>The mission's name.</summary>
    public string MissionName { get; }

    /// <summary>The simulated vehicle the mission drives.</summary>
    public SimulatedVehicle Vehicle { get; }

    /// <summary>The queue the rows run on.</summary>
    public SimpleAgvInterface Queue { get; }

    /// <summary>The mission's start on <see cref="PilotBase.Clock"/> of the vehicle, ns.</summary>
    public long StartTimestamp { get; }

    /// <summary>The path each <c>line</c> and <c>path</c> action plans, in mission order.</summary>
    public IReadOnlyList<MissionPlannedPath> PlannedPaths { get; }

    /// <summary>The mission's obstacles with the mission time span they are in the world.</summary>
    public IReadOnlyList<MissionObstacle> Obstacles { get; }

    /// <summary>Every DriveTask the run has started so far, in order (their statistics are the run's tick timing).</summary>
    public IReadOnlyList<DriveTask> DriveTasks => _executor.Tasks;

    /// <summary>
    /// What stopped a DriveTask of this run that ended by a condition: <c>obstacle</c> or <c>timeout</c>
    /// (the condition's type in the mission file), or null for a task of another run or another reason.
    /// </summary>
    /// <param name="task">A task of <see cref="DriveTasks"/>.</param>
    /// <returns>The condition's type, or null.</returns>
    /// <exception cref="ArgumentNullException"><paramref name="task"/> is null.</exception>
    public string? FiredConditionType(DriveTask task)
    {
        ArgumentNullException.ThrowIfNull(task);
        return task.StopReason == StopReason.ConditionFired ? _executor.ConditionType(task.Id, task.stopped_reason) : null;
    }

    /// <summary>
    /// Pauses the vehicle at once (an operator's pause, as VDA 5050's <c>startPause</c>): the running
    /// movement is stopped (drives zeroed, braking as any stop) and the vehicle is then held standing by
    /// a DriveTask of its own until <see cref="ResumeMotion"/>; the action then goes on from where the
    /// vehicle stands (a line is re-planned from the pose to its end, a path projects the pose onto
    /// itself, a wait or a steer starts over). The queue's row stays running, the queue is not paused:
    /// for a hold before the next row, use <see cref="SimpleAgvInterface.Pause"/>. A stop of the queue,
    /// <c>DriveStop</c> or the watchdog end a paused row as they end any. Idempotent.
    /// </summary>
    public void PauseMotion() => _executor.PauseMotion();

    /// <summary>Ends <see cref="PauseMotion"/>: the vehicle drives on with the action it was in. Idempotent.</summary>
    public void ResumeMotion() => _executor.ResumeMotion();

    /// <summary>Whether the motion is paused (<see cref="PauseMotion"/>).</summary>
    public bool MotionPaused => _executor.MotionPaused;

    /// <summary>Whether <paramref name="task"/>, a task of <see cref="DriveTasks"/>, was stopped by <see cref="PauseMotion"/> (its stop is a pause, not a cancel).</summary>
    /// <param name="task">The task.</param>
    /// <returns>True for a movement a pause stopped.</returns>
    /// <exception cref="ArgumentNullException"><paramref name="task"/> is null.</exception>
    public bool StoppedByPause(DriveTask task)
    {
        ArgumentNullException.ThrowIfNull(task);
        return _executor.WasStoppedForPause(task.Id);
    }

    /// <summary>The part of the mission running now (<c>row 2 'dock', action 0 'approach' (line)</c>), or null before the first and after the last.</summary>
    public string? CurrentActivity => _executor.Current is { } p
        ? string.Create(CultureInfo.InvariantCulture, $"row {p.Row} '{p.RowName}', action {p.Action} '{p.ActionName}' ({p.Phase})")
        : null;
}
