using ClumsyCore;

namespace Clumsy.Vda5050.Tests;

/// <summary>
/// A plain kinematic tricycle whose pose reader blocks (on the clock, as a hung localisation
/// would) once the vehicle has passed <see cref="StallAtX"/>, inside a DriveTask's control cycle:
/// the case the watchdog is for.
/// </summary>
internal sealed class StallingPilot : PilotBase
{
    private readonly Lock _lock = new();
    private double _x;
    private double _y;
    private double _h;
    private long _t;
    private int _stalled;

    public StallingPilot(DriveClock clock)
        : base("stalling", clock)
    {
        AddDrive("wheel");
        _t = clock.Timestamp;
    }

    /// <summary>Where the pose reader blocks, mm.</summary>
    public double StallAtX { get; set; } = double.PositiveInfinity;

    public bool Stalled => Volatile.Read(ref _stalled) != 0;

    public double X
    {
        get
        {
            lock (_lock)
            {
                Integrate();
                return _x;
            }
        }
    }

    public override Pose ReadPose()
    {
        Pose p;
        lock (_lock)
        {
            Integrate();
            p = new Pose(_x, _y, _h, _t);
        }

        if (p.X >= StallAtX && DriveTask.Current is not null && Interlocked.Exchange(ref _stalled, 1) == 0)
        {
            Clock.Sleep(TimeSpan.FromSeconds(1)); // blocks the control cycle; a movement must never do this
        }

        return p;
    }

    public override ObstacleReading ReadObstacle() => new(double.PositiveInfinity, Clock.Timestamp, true);

    private void Integrate()
    {
        long now = Clock.Timestamp;
        double dt = (now - _t) / 1e9;
        _t = now;
        (double v, double delta) = DObject.Read();
        _x += v * Math.Cos(delta) * Math.Cos(_h) * dt;
        _y += v * Math.Cos(delta) * Math.Sin(_h) * dt;
        _h += v * Math.Sin(delta) / Wheelbase * dt;
    }
}
