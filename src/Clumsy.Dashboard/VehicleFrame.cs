using ClumsyCore;

namespace Clumsy.Dashboard;

/// <summary>A vehicle's state at one update.</summary>
/// <remarks>Lengths mm, angles rad, speeds mm/s (the page shows metres and degrees).</remarks>
public sealed class VehicleFrame
{
    /// <summary>A frame of a simulated vehicle's state: pose, speeds and steering, commanded and actual.</summary>
    /// <param name="state">The vehicle's snapshot (<see cref="Clumsy.Sim.SimulatedVehicle.Snapshot"/>).</param>
    /// <param name="startTimestamp">The run's start on the vehicle's clock, ns: <see cref="Time"/> counts from it.</param>
    /// <param name="name">What <see cref="State"/> says.</param>
    /// <param name="activity">What <see cref="Activity"/> says, or null.</param>
    /// <param name="remark">What <see cref="Remark"/> says, or null.</param>
    /// <param name="rows">The rows, or null for none.</param>
    /// <returns>The frame.</returns>
    public static VehicleFrame FromSimulated(Clumsy.Sim.SimulatedVehicleState state, long startTimestamp, string name = "running", string? activity = null, string? remark = null, IReadOnlyList<DashboardRow>? rows = null) => new()
    {
        Time = DriveClock.ToTimeSpan(state.Timestamp - startTimestamp),
        ClockTimestamp = state.Timestamp,
        X = state.X,
        Y = state.Y,
        Heading = state.Heading,
        Speed = state.Speed,
        CommandedSpeed = state.CommandedSpeed,
        SteeringAngle = state.SteeringAngle,
        CommandedSteeringAngle = state.CommandedAngle,
        State = name,
        Activity = activity,
        Remark = remark,
        Rows = rows ?? [],
    };

    /// <summary>Time since the run's start on the vehicle's clock.</summary>
    public TimeSpan Time { get; init; }

    /// <summary>The vehicle clock's timestamp of this frame, ns (<see cref="DriveClock.Timestamp"/>): relates <see cref="Time"/> to the DriveTasks' timestamps.</summary>
    public long ClockTimestamp { get; init; }

    /// <summary>True X of the reference point (the rear axle's centre), mm.</summary>
    public double X { get; init; }

    /// <summary>True Y, mm.</summary>
    public double Y { get; init; }

    /// <summary>True heading, rad.</summary>
    public double Heading { get; init; }

    /// <summary>Actual drive speed, mm/s.</summary>
    public double Speed { get; init; }

    /// <summary>Commanded drive speed, mm/s.</summary>
    public double CommandedSpeed { get; init; }

    /// <summary>Actual steering angle, rad.</summary>
    public double SteeringAngle { get; init; }

    /// <summary>Commanded steering angle, rad.</summary>
    public double CommandedSteeringAngle { get; init; }

    /// <summary>Where the vehicle is as a whole: <c>running</c>, <c>paused</c>, <c>halted</c>, <c>idle</c>, <c>ended</c>, ….</summary>
    public string State { get; init; } = "running";

    /// <summary>What it does now (the row and action, or the order and node), or null.</summary>
    public string? Activity { get; init; }

    /// <summary>A remark to show beside the state (why the queue halted, why the run ended), or null.</summary>
    public string? Remark { get; init; }

    /// <summary>The queue's rows (or the order's steps) with their states.</summary>
    public IReadOnlyList<DashboardRow> Rows { get; init; } = [];

    /// <summary>
    /// Tick statistics the vehicle knows itself (a replay reads them from its log); null: the page
    /// merges those of <see cref="DashboardVehicle.DriveTasks"/>.
    /// </summary>
    public DashboardTicks? Ticks { get; init; }

    /// <summary>Where and why the vehicle stopped, as the vehicle knows it (a replay's stop records up to its position); null: the page notes the stops of <see cref="DashboardVehicle.DriveTasks"/>.</summary>
    public IReadOnlyList<DashboardStop>? Stops { get; init; }
}
