using System.Globalization;
using ClumsyCore;

namespace Clumsy.Sim.Missions;

/// <summary>
/// Turns a mission's rows into <see cref="SimpleAgvInterface"/> rows of <see cref="QueueAction"/>s
/// and runs each action on the queue's thread: one DriveTask per movement with its stop conditions
/// (<c>DoUntil</c>), and, for a <c>line</c> with <c>onObstacle</c>, the wait for clearance and the
/// re-planned rest of the segment.
/// </summary>
/// <remarks>
/// <see cref="Validate"/> constructs every movement and condition once, so their own parameter checks
/// run before anything moves. Every DriveTask started is kept for the statistics. The actions run one
/// at a time on the queue's thread; the other members may be read from any thread.
/// </remarks>
internal sealed class MissionExecutor
{
    /// <summary>The line-following defaults, for tuning values a mission leaves out.</summary>
    private static readonly SteeringLineFollowing s_line = new();

    /// <summary>The path movement's defaults, for tuning a mission leaves out.</summary>
    private static readonly SteeringPathFollowing s_path = new();

    /// <summary>The SteerTo defaults.</summary>
    private static readonly SteerTo s_steer = new();

    /// <summary>The WaitForClearance defaults.</summary>
    private static readonly WaitForClearance s_waitClear = new() { distClear = 1 };

    /// <summary>The ObstacleCloseCheck defaults.</summary>
    private static readonly ObstacleCloseCheck s_obstacle = new();

    /// <summary>The ProtectiveFieldCheck defaults.</summary>
    private static readonly ProtectiveFieldCheck s_field = new();

    /// <summary>The protective field made last (the running action's, if it has one): its cause, once it fired, names what it saw.</summary>
    private ProtectiveFieldCheck? _lastField;

    /// <summary>Guards <see cref="_tasks"/> and <see cref="_notes"/>.</summary>
    private readonly Lock _lock = new();

    /// <summary><see cref="RunTask"/>'s result for a movement stopped by <see cref="PauseMotion"/>.</summary>
    private const int PausedResult = -1;

    /// <summary>Whether the motion is paused (<see cref="PauseMotion"/>); under <see cref="_lock"/>.</summary>
    private bool _pauseWanted;

    /// <summary>The movement's DriveTask running now (not a hold), or null; under <see cref="_lock"/>.</summary>
    private DriveTask? _motion;

    /// <summary>The DriveTask <see cref="PauseMotion"/> stopped, so its stop reads as a pause; under <see cref="_lock"/>.</summary>
    private DriveTask? _stoppedForPause;

    /// <summary>The ids of every DriveTask a pause stopped; under <see cref="_lock"/>.</summary>
    private readonly HashSet<long> _pausedTaskIds = [];

    /// <summary>Every DriveTask started, in order.</summary>
    private readonly List<DriveTask> _tasks = [];

    /// <summary>The stop conditions of every DriveTask started, by its id (for a live view: what a fired condition id means).</summary>
    private readonly Dictionary<long, IReadOnlyList<ConditionSpec>> _conditionsOf = [];

    /// <summary>What happened in each action beyond its state, keyed by (row, action).</summary>
    private readonly Dictionary<(int Row, int Action), List<string>> _notes = [];

    /// <summary>The mission.</summary>
    private readonly Mission _mission;

    /// <summary>The vehicle.</summary>
    private readonly SimulatedVehicle _vehicle;

    /// <summary>The tick and stop recorder.</summary>
    private readonly RunRecorder _recorder;

    /// <summary>The part of the mission running now, for the progress display (null before the first and after the last).</summary>
    private volatile ProgressPoint? _current;

    /// <summary>Creates the executor.</summary>
    /// <param name="mission">The mission.</param>
    /// <param name="vehicle">The vehicle every movement drives.</param>
    /// <param name="recorder">Where ticks and stops are recorded.</param>
    public MissionExecutor(Mission mission, SimulatedVehicle vehicle, RunRecorder recorder)
    {
        _mission = mission;
        _vehicle = vehicle;
        _recorder = recorder;
    }

    /// <summary>The part of the mission running now, or null.</summary>
    public ProgressPoint? Current => _current;

    /// <summary>Every DriveTask started so far, in order.</summary>
    public IReadOnlyList<DriveTask> Tasks
    {
        get
        {
            lock (_lock)
            {
                return _tasks.ToArray();
            }
        }
    }

    /// <summary>Constructs every movement and condition of the mission once (nothing runs), so their own checks run now.</summary>
    /// <exception cref="MissionException">A parameter is refused; the message names the row, the action and the field.</exception>
    public void Validate()
    {
        foreach ((RowSpec row, ActionSpec action) in _mission.AllActions)
        {
            var where = new MissionLocation(row.Index, row.Name, action.Index, action.Type);
            Check(where, null, () => Movement(action));
            foreach (ConditionSpec c in action.Until)
            {
                string prefix = Invariant($"until[{c.Index}].");
                Check(where, prefix, () => Condition(c));
            }

            if (action is LineAction { OnObstacle: { } recovery })
            {
                Check(where, "onObstacle.waitClear.", () => Movement(recovery.WaitClear));
            }
        }
    }

    /// <summary>The queue row for <paramref name="row"/>: one named action per mission action.</summary>
    /// <param name="row">The row.</param>
    /// <returns>The actions.</returns>
    public QueueAction[] BuildRow(RowSpec row) =>
        [.. row.Actions.Select(a => new QueueAction(a.Name, () => Run(row, a)))];

    /// <summary>What happened in an action beyond its state (obstacle stops, conditions that fired), or an empty list.</summary>
    /// <param name="row">The row.</param>
    /// <param name="action">The action.</param>
    /// <returns>The notes, in order.</returns>
    public IReadOnlyList<string> NotesOf(int row, int action)
    {
        lock (_lock)
        {
            return _notes.TryGetValue((row, action), out List<string>? list) ? list.ToArray() : [];
        }
    }

    /// <summary>The type (<c>obstacle</c>, <c>timeout</c>) of the condition <paramref name="id"/> of a DriveTask this executor started, or null.</summary>
    /// <param name="taskId">The task's <see cref="DriveTask.Id"/>.</param>
    /// <param name="id">The condition's id (its <c>stopped_reason</c>).</param>
    /// <returns>The type, or null if unknown.</returns>
    public string? ConditionType(long taskId, int id)
    {
        lock (_lock)
        {
            return _conditionsOf.TryGetValue(taskId, out IReadOnlyList<ConditionSpec>? until) && id >= 1 && id <= until.Count ? until[id - 1].Type : null;
        }
    }

    /// <summary>Marks the mission as over for the progress display.</summary>
    public void Finished() => _current = null;

    private static string Invariant(FormattableString s) => s.ToString(CultureInfo.InvariantCulture);

    /// <summary>Runs <paramref name="construct"/>; a refused parameter becomes a <see cref="MissionException"/>.</summary>
    private void Check(MissionLocation where, string? prefix, Func<IEnumerable<bool>> construct)
    {
        try
        {
            _ = construct();
        }
        catch (ArgumentException ex)
        {
            // The parameter checks say which parameter and what is wrong (ParameterRange); any other refusal keeps its own words.
            ParameterRangeError? error = ParameterRange.TryGet(ex, out ParameterRangeError? e) ? e : null;
            string? param = error is null ? ex.ParamName : error.Parameter;
            string field = param switch
            {
                null => prefix?.TrimEnd('.') ?? string.Empty,
                "timeout" when prefix is not null && prefix.StartsWith("until[", StringComparison.Ordinal) => prefix + "ms",
                _ => prefix + param,
            };
            throw new MissionException(_mission.Source, where.WithField(field.Length == 0 ? null : field), error?.Problem ?? ex.Message.TrimEnd('.'), ex);
        }
    }

    /// <summary>Runs one action on the queue's thread.</summary>
    private void Run(RowSpec row, ActionSpec action)
    {
        if (action is LineAction line)
        {
            RunLine(row, line);
            return;
        }

        int fired;
        while ((fired = RunTask(row, action, action.Type, Movement(action), action.Until)) == PausedResult)
        {
            // Paused mid-action: held (in RunTask), then the action again from where the vehicle stands
            // (a path projects the pose onto itself; a wait or a steer starts over).
        }

        if (fired > 0)
        {
            ConditionFired(row, action, action.Until[fired - 1]);
        }
    }

    /// <summary>
    /// Pauses the motion at once: the running movement is stopped (drives zeroed) and the vehicle is
    /// held standing (a <see cref="PauseHold"/> DriveTask) until <see cref="ResumeMotion"/>; the action
    /// then goes on from where the vehicle stands (a line is re-planned from the pose to its end). The
    /// queue's row stays running. Idempotent.
    /// </summary>
    public void PauseMotion()
    {
        DriveTask? stop;
        lock (_lock)
        {
            _pauseWanted = true;
            stop = _motion is { IsCompleted: false } m ? m : null;
            _stoppedForPause = stop ?? _stoppedForPause;
        }

        stop?.Stop();
    }

    /// <summary>Ends a pause: the hold ends at its next cycle and the action goes on. Idempotent.</summary>
    public void ResumeMotion()
    {
        lock (_lock)
        {
            _pauseWanted = false;
        }
    }

    /// <summary>Whether the motion is paused.</summary>
    public bool MotionPaused
    {
        get
        {
            lock (_lock)
            {
                return _pauseWanted;
            }
        }
    }

    /// <summary>While paused: holds the vehicle (a DriveTask of its own, so a stop of the queue ends it as it ends any movement).</summary>
    private void HoldWhilePaused(RowSpec row, ActionSpec action)
    {
        if (!MotionPaused)
        {
            return;
        }

        RunTaskCore(row, action, "paused", new PauseHold { Pilot = _vehicle, Resumed = () => !MotionPaused }.Get(), [], motion: false);
    }

    /// <summary>A line: follow it; on an obstacle stop with <c>onObstacle</c>, wait until clear and drive on from where the vehicle is.</summary>
    private void RunLine(RowSpec row, LineAction line)
    {
        double sx = line.SrcX;
        double sy = line.SrcY;
        double length = Math.Sqrt(((line.DstX - sx) * (line.DstX - sx)) + ((line.DstY - sy) * (line.DstY - sy)));
        double ux = (line.DstX - sx) / length;
        double uy = (line.DstY - sy) / length;
        double tolerance = line.GoalTolerance ?? s_line.goalTolerance;
        string phase = "line";
        int stops = 0;
        while (true)
        {
            int fired = RunTask(row, line, phase, LineMovement(line, sx, sy), line.Until);
            if (fired == 0)
            {
                return;
            }

            if (fired == PausedResult)
            {
                // Held meanwhile (in RunTask); the rest of the segment from where the vehicle stands.
                Pose here = _vehicle.ReadPose();
                if (((line.DstX - here.X) * ux) + ((line.DstY - here.Y) * uy) <= tolerance)
                {
                    return;
                }

                (sx, sy) = (here.X, here.Y);
                phase = "line (after a pause)";
                continue;
            }

            ConditionSpec condition = line.Until[fired - 1];
            if (condition is not ObstacleCondition || line.OnObstacle is not { } recovery)
            {
                ConditionFired(row, line, condition);
                return;
            }

            stops++;
            if (stops > recovery.MaxStops)
            {
                throw new InvalidOperationException(Invariant(
                    $"Row {row.Index} '{row.Name}', action {line.Index} ({line.Type}): stopped by an obstacle {stops} times; onObstacle.maxStops is {recovery.MaxStops}."));
            }

            long stoppedAt = _vehicle.Clock.Timestamp;
            RunTask(row, line, Invariant($"waitClear #{stops}"), Movement(recovery.WaitClear), recovery.WaitClear.Until);
            double waited = (_vehicle.Clock.Timestamp - stoppedAt) / 1e9;
            if (!recovery.Resume)
            {
                Note(row, line, Invariant($"obstacle stop, clear after {waited:0.0} s, not resumed"));
                return;
            }

            // Re-plan the rest of the segment from where the localisation says the vehicle is.
            Pose p = _vehicle.ReadPose();
            double remaining = ((line.DstX - p.X) * ux) + ((line.DstY - p.Y) * uy);
            Note(row, line, Invariant($"obstacle stop #{stops} {remaining / 1000:0.00} m short of dst, clear after {waited:0.0} s, resumed"));
            if (remaining <= tolerance)
            {
                return;
            }

            sx = p.X;
            sy = p.Y;
            phase = Invariant($"line (resumed #{stops})");
        }
    }

    /// <summary>A condition that fired ended the action; with <c>"fail": true</c> it fails it.</summary>
    private void ConditionFired(RowSpec row, ActionSpec action, ConditionSpec condition)
    {
        string what = condition switch
        {
            ObstacleCondition { DistThres: double d } => Invariant($"obstacle closer than {d:0} mm"),
            ObstacleCondition { Implicit: true } => "the protective field, the obstacle stop of every line and path action that names none: " + (_lastField?.LastCause ?? "an obstacle"),
            ObstacleCondition => "the protective field: " + (_lastField?.LastCause ?? "an obstacle"),
            TimeoutCondition t => Invariant($"timeout after {t.Ms:0} ms"),
            _ => condition.Type,
        };
        if (!condition.Fail)
        {
            Note(row, action, Invariant($"ended by until[{condition.Index}] ({what})"));
            return;
        }

        string message = condition is ObstacleCondition { Implicit: true }
            ? Invariant($"Row {row.Index} '{row.Name}', action {action.Index} ({action.Type}): stopped by {what}; add an obstacle condition with onObstacle to wait and go on instead.")
            : Invariant($"Row {row.Index} '{row.Name}', action {action.Index} ({action.Type}): stopped by until[{condition.Index}] ({what}), which has \"fail\": true.");
        throw condition is TimeoutCondition ? new TimeoutException(message) : new InvalidOperationException(message);
    }

    /// <summary>Runs one movement as a DriveTask with its conditions and waits for it; records ticks and stops.</summary>
    /// <returns>The DriveTask's <c>stopped_reason</c>: 0, or the id of the condition that fired.</returns>
    private int RunTask(RowSpec row, ActionSpec action, string phase, IEnumerable<bool> movement, IReadOnlyList<ConditionSpec> until)
    {
        HoldWhilePaused(row, action);
        return RunTaskCore(row, action, phase, movement, until, motion: true);
    }

    /// <summary><see cref="RunTask"/> without the hold first; <paramref name="motion"/>: a movement <see cref="PauseMotion"/> stops (not the hold itself).</summary>
    /// <returns>The DriveTask's <c>stopped_reason</c>, or <see cref="PausedResult"/> when <see cref="PauseMotion"/> stopped it.</returns>
    private int RunTaskCore(RowSpec row, ActionSpec action, string phase, IEnumerable<bool> movement, IReadOnlyList<ConditionSpec> until, bool motion)
    {
        // Conditions are made before the task starts, so nothing can throw between its start and its Wait.
        (int Id, ConditionSpec Spec, IEnumerable<bool> Sequence)[] conditions = [.. until.Select(c => (c.Id, c, Condition(c)))];
        _current = new ProgressPoint(row.Index, row.Name, action.Index, action.Name, phase);
        var options = new DriveTaskOptions { Name = Invariant($"row{row.Index}.{action.Index}.{phase}") };
        DriveTask task = DriveTask.WaitDriveTaskBegin(_recorder.Wrap(movement, row.Index, action.Index, phase), options);
        bool pauseNow;
        lock (_lock)
        {
            _tasks.Add(task);
            _conditionsOf[task.Id] = until;
            pauseNow = motion && _pauseWanted; // paused between the hold and this start
            if (motion)
            {
                _motion = task;
                _stoppedForPause = pauseNow ? task : _stoppedForPause;
            }
        }

        if (pauseNow)
        {
            task.Stop();
        }

        foreach ((int id, _, IEnumerable<bool> sequence) in conditions)
        {
            task.DoUntil(sequence, id); // not started if the task is already stopping or has ended
            if (task.State != DriveTaskState.Running)
            {
                break; // the movement ended before its conditions were all added
            }
        }

        int result;
        try
        {
            result = task.Wait();
        }
        catch (DriveStoppedException ex) when (ex.Reason == StopReason.StopRequested && StoppedForPause(task))
        {
            _recorder.MarkStop(row.Index, action.Index, StopKind.Stopped, "paused");
            return PausedResult;
        }
        catch (DriveStoppedException ex)
        {
            _recorder.MarkStop(row.Index, action.Index, StopKind.Stopped, ex.Reason == StopReason.Watchdog ? "watchdog" : ex.Reason.ToString());
            throw;
        }
        catch (Exception)
        {
            _recorder.MarkStop(row.Index, action.Index, StopKind.Faulted, "exception");
            throw;
        }

        finally
        {
            lock (_lock)
            {
                if (ReferenceEquals(_motion, task))
                {
                    _motion = null;
                }
            }
        }

        if (result > 0)
        {
            ConditionSpec fired = conditions.First(c => c.Id == result).Spec;
            _recorder.MarkStop(row.Index, action.Index, StopKind.Condition, fired.Type);
        }

        return result;
    }

    /// <summary>Whether <see cref="PauseMotion"/> stopped <paramref name="task"/> (and forgets it).</summary>
    private bool StoppedForPause(DriveTask task)
    {
        lock (_lock)
        {
            if (!ReferenceEquals(_stoppedForPause, task))
            {
                return false;
            }

            _stoppedForPause = null;
            _pausedTaskIds.Add(task.Id);
            return true;
        }
    }

    /// <summary>Whether a pause stopped the task with this id.</summary>
    public bool WasStoppedForPause(long taskId)
    {
        lock (_lock)
        {
            return _pausedTaskIds.Contains(taskId);
        }
    }

    private void Note(RowSpec row, ActionSpec action, string note)
    {
        lock (_lock)
        {
            if (!_notes.TryGetValue((row.Index, action.Index), out List<string>? list))
            {
                _notes[(row.Index, action.Index)] = list = [];
            }

            list.Add(note);
        }
    }

    /// <summary>The movement of an action (for a line: from its src).</summary>
    private IEnumerable<bool> Movement(ActionSpec action) => action switch
    {
        LineAction l => LineMovement(l, l.SrcX, l.SrcY),
        PathAction p => new SteeringPathFollowing
        {
            Pilot = _vehicle,
            path = p.Path,
            basespeed = p.BaseSpeed,
            acceleration = p.Acceleration ?? s_path.acceleration,
            deceleration = p.Deceleration ?? s_path.deceleration,
            lateralAcceleration = p.LateralAcceleration ?? s_path.lateralAcceleration,
            lookahead = p.Lookahead ?? s_path.lookahead,
            maxSteer = p.MaxSteer ?? s_path.maxSteer,
            goalTolerance = p.GoalTolerance ?? s_path.goalTolerance,
            creepSpeed = p.CreepSpeed ?? s_path.creepSpeed,
        }.Follow(),
        SteerAction s => new SteerTo
        {
            Pilot = _vehicle,
            angle = s.Angle,
            tolerance = s.Tolerance ?? s_steer.tolerance,
            timeout = s.Timeout ?? s_steer.timeout,
        }.Get(),
        WaitAction w => new TimedWait { Pilot = _vehicle, duration = w.Duration }.Get(),
        WaitClearAction c => new WaitForClearance
        {
            Pilot = _vehicle,
            distClear = c.DistClear,
            holdTime = c.HoldTime ?? s_waitClear.holdTime,
            staleAfter = c.StaleAfter ?? s_waitClear.staleAfter,
            timeout = c.Timeout ?? s_waitClear.timeout,
        }.Get(),
        StallAction s => new StallMovement { Pilot = _vehicle, speed = s.Speed, after = s.After, duration = s.Duration }.Get(),
        FailAction f => new FailMovement { Pilot = _vehicle, message = f.Message, speed = f.Speed, after = f.After }.Get(),
        _ => throw new InvalidOperationException($"Unknown action type '{action.Type}'."),
    };

    private IEnumerable<bool> LineMovement(LineAction l, double srcX, double srcY) => new SteeringLineFollowing
    {
        Pilot = _vehicle,
        srcX = srcX,
        srcY = srcY,
        dstX = l.DstX,
        dstY = l.DstY,
        basespeed = l.BaseSpeed,
        acceleration = l.Acceleration ?? s_line.acceleration,
        deceleration = l.Deceleration ?? s_line.deceleration,
        lookahead = l.Lookahead ?? s_line.lookahead,
        maxSteer = l.MaxSteer ?? s_line.maxSteer,
        goalTolerance = l.GoalTolerance ?? s_line.goalTolerance,
        creepSpeed = l.CreepSpeed ?? s_line.creepSpeed,
        wheelbase = l.Wheelbase ?? s_line.wheelbase,
    }.Follow();

    private IEnumerable<bool> Condition(ConditionSpec c) => c switch
    {
        ObstacleCondition { DistThres: double d } o => new ObstacleCloseCheck { Pilot = _vehicle, distThres = d, staleAfter = o.StaleAfter ?? s_obstacle.staleAfter }.Get(),
        ObstacleCondition o => (_lastField = new ProtectiveFieldCheck
        {
            Pilot = _vehicle,
            staleAfter = o.StaleAfter ?? s_field.staleAfter,
            margin = o.Margin ?? s_field.margin,

            // The vehicle's own braking limit, unless the mission says less (never more than the field
            // accepts); no brake lag: the simulated drive, commanded 0, brakes at that limit from its next
            // physics step (its speed lag would ask for more).
            deceleration = o.Deceleration ?? Math.Min(_vehicle.Options.MaxDeceleration, 20_000),
            brakeLag = 0,
        }).Get(),
        TimeoutCondition t => new TimeoutCheck { Pilot = _vehicle, timeout = t.Ms }.Get(),
        _ => throw new InvalidOperationException($"Unknown condition type '{c.Type}'."),
    };
}
