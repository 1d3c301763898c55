using System.Globalization;
using Clumsy.Sim;
using Clumsy.Sim.Missions;
using ClumsyCore;

namespace Clumsy.Dashboard;

/// <summary>A mission's vehicle on the page: the simulated vehicle, its queue and the mission's plan.</summary>
/// <remarks>See <see cref="DashboardVehicle"/> for the threads; after the run, the last frame stays.</remarks>
internal sealed class MissionDashboardVehicle : DashboardVehicle
{
    private readonly MissionRunView _run;
    private readonly DashboardPath[] _paths;
    private volatile VehicleFrame? _final;

    public MissionDashboardVehicle(MissionRunView run)
        : base(run.Vehicle.Name)
    {
        _run = run;
        _paths = [.. run.PlannedPaths.Select(p => DashboardPath.FromPath(string.Create(CultureInfo.InvariantCulture, $"row {p.Row}.{p.Action}"), p.Path))];
    }

    public override long SceneVersion
    {
        get
        {
            if (_final is not null)
            {
                return -1;
            }

            // Which obstacles are in the world now: a bit each (the first 62), so the scene is sent again when one appears or goes.
            IReadOnlyList<Obstacle> present = _run.Vehicle.Obstacles;
            long version = 0;
            for (int i = 0; i < _run.Obstacles.Count && i < 62; i++)
            {
                if (Contains(present, _run.Obstacles[i].Obstacle))
                {
                    version |= 1L << i;
                }
            }

            return version;
        }
    }

    public override IReadOnlyList<DriveTask> DriveTasks => _run.DriveTasks;

    public void MarkEnded()
    {
        VehicleFrame last = CaptureLive();
        _final = new VehicleFrame
        {
            Time = last.Time,
            ClockTimestamp = last.ClockTimestamp,
            X = last.X,
            Y = last.Y,
            Heading = last.Heading,
            Speed = last.Speed,
            CommandedSpeed = last.CommandedSpeed,
            SteeringAngle = last.SteeringAngle,
            CommandedSteeringAngle = last.CommandedSteeringAngle,
            State = "ended",
            Activity = null,
            Remark = "the run is over",
            Rows = last.Rows,
        };
    }

    public override VehicleFrame Capture() => _final ?? CaptureLive();

    public override VehicleScene CaptureScene()
    {
        SimulatedVehicleOptions o = _run.Vehicle.Options;
        IReadOnlyList<Obstacle> present = _final is null ? _run.Vehicle.Obstacles : [];
        return new VehicleScene
        {
            Wheelbase = o.Wheelbase,
            FrontOverhang = o.FrontOverhang,
            RearOverhang = o.RearOverhang,
            Width = o.Width,
            Paths = _paths,
            Obstacles = [.. _run.Obstacles.Select(m => new DashboardObstacle(
                m.Obstacle.Name,
                m.Obstacle.X,
                m.Obstacle.Y,
                m.Obstacle.Radius,
                Contains(present, m.Obstacle),
                Times(m)))],
        };
    }

    public override DashboardCommandResult Execute(DashboardCommand command)
    {
        if (_final is not null)
        {
            return new DashboardCommandResult(false, "the run is over");
        }

        try
        {
            switch (command)
            {
                case DashboardCommand.Pause:
                    _run.PauseMotion();
                    return new DashboardCommandResult(true, "paused: the vehicle stops now and is held; resume drives on with the action it was in");
                case DashboardCommand.Resume:
                    _run.ResumeMotion();
                    _run.Queue.Resume();
                    return new DashboardCommandResult(true, "resumed: the vehicle drives on (and a queue halted by a safety stop goes on)");
                case DashboardCommand.Cancel:
                    int skipped = _run.Queue.Stop("cancelled from the dashboard");
                    _run.ResumeMotion(); // the queue stops whatever the row would start next: no pause left behind
                    return new DashboardCommandResult(true, string.Create(CultureInfo.InvariantCulture, $"cancelled: the running row stopped (drives zeroed), {skipped} waiting row(s) skipped"));
                case DashboardCommand.EmergencyStop:
                    _run.Vehicle.DriveStop();
                    return new DashboardCommandResult(true, "emergency stop: DriveStop(), every drive zeroed");
                default:
                    return new DashboardCommandResult(false, $"unknown command {command}");
            }
        }
        catch (Exception ex) when (ex is ObjectDisposedException or InvalidOperationException)
        {
            return new DashboardCommandResult(false, $"not done: {ex.Message}");
        }
    }

    /// <summary>Whether a pause stopped the task (its stop mark says "paused", not "cancel").</summary>
    public bool StoppedByPause(DriveTask task) => _run.StoppedByPause(task);

    /// <summary>What stopped a task by a condition, in the mission's words.</summary>
    public string DescribeCondition(DriveTask task) =>
        _run.FiredConditionType(task) is { } type
            ? string.Create(CultureInfo.InvariantCulture, $"{type} (until[{task.stopped_reason - 1}])")
            : string.Create(CultureInfo.InvariantCulture, $"condition {task.stopped_reason}");

    private static bool Contains(IReadOnlyList<Obstacle> list, Obstacle o)
    {
        foreach (Obstacle p in list)
        {
            if (ReferenceEquals(p, o))
            {
                return true;
            }
        }

        return false;
    }

    private static string? Times(MissionObstacle m) => (m.AppearAt, m.DisappearAt) switch
    {
        ({ Ticks: 0 }, null) => null,
        (TimeSpan a, null) => string.Create(CultureInfo.InvariantCulture, $"from {a.TotalSeconds:0.#} s"),
        (TimeSpan a, TimeSpan d) => string.Create(CultureInfo.InvariantCulture, $"{a.TotalSeconds:0.#} s – {d.TotalSeconds:0.#} s"),
    };

    private VehicleFrame CaptureLive()
    {
        SimulatedVehicleState s = _run.Vehicle.Snapshot();
        SimpleAgvInterface queue = _run.Queue;
        IReadOnlyList<QueueRowInfo> info = queue.queueInfo;
        var rows = new DashboardRow[info.Count];
        for (int i = 0; i < rows.Length; i++)
        {
            QueueRowInfo r = info[i];
            IReadOnlyList<QueueItemState> actions = r.ActionStates;
            var states = new string[actions.Count];
            for (int a = 0; a < states.Length; a++)
            {
                states[a] = actions[a].ToString();
            }

            rows[i] = new DashboardRow(r.Index, r.Name, r.State.ToString(), states, r.exception?.Message ?? r.SkipReason);
        }

        QueueState state = queue.State;
        string? remark = queue.HaltedBy is { SafetyStop: { } why } halted
            ? string.Create(CultureInfo.InvariantCulture, $"halted after a safety stop ({why}) in row {halted.Index} '{halted.Name}'")
            : null;
        string name = state switch
        {
            QueueState.Running when _run.MotionPaused => "paused",
            QueueState.Running when queue.IsPaused => "pausing",
            _ => state.ToString().ToLowerInvariant(),
        };
        return VehicleFrame.FromSimulated(s, _run.StartTimestamp, name, _run.CurrentActivity, remark, rows);
    }
}
