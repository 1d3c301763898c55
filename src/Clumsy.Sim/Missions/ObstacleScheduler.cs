using System.Globalization;
using ClumsyCore;

namespace Clumsy.Sim.Missions;

/// <summary>
/// Puts a mission's obstacles into the simulated world and takes them out at their
/// <c>appearAt</c> / <c>disappearAt</c> times, from a thread that takes part in the vehicle's clock
/// (so on a <see cref="VirtualClock"/> the changes fall exactly on their times). Obstacles that are
/// there from the start are added by the constructor, before anything moves.
/// </summary>
/// <remarks>Dispose it when the mission ends: the thread stops at once, whatever is still pending.</remarks>
internal sealed class ObstacleScheduler : IDisposable
{
    /// <summary>The vehicle whose world it changes.</summary>
    private readonly SimulatedVehicle _vehicle;

    /// <summary>The changes still to make, in time order.</summary>
    private readonly (long AtNs, bool Add, ObstacleSpec Spec)[] _events;

    /// <summary>The mission start.</summary>
    private readonly long _t0;

    /// <summary>Told about every change (on the scheduler's thread).</summary>
    private readonly Action<long, string> _onChange;

    /// <summary>Set to end the thread.</summary>
    private readonly ClockSignal _stop;

    /// <summary>Set by the thread as its last act.</summary>
    private readonly ClockSignal _done;

    /// <summary>The thread, or null when there is nothing to schedule.</summary>
    private readonly Thread? _thread;

    /// <summary>Whether it has been disposed.</summary>
    private int _disposed;

    /// <summary>Adds the obstacles present from the start and starts the thread for the others.</summary>
    /// <param name="vehicle">The vehicle.</param>
    /// <param name="obstacles">The mission's obstacles.</param>
    /// <param name="t0">The mission start, on the vehicle's clock.</param>
    /// <param name="onChange">Told (time since start in ns, text) about each change.</param>
    public ObstacleScheduler(SimulatedVehicle vehicle, IReadOnlyList<ObstacleSpec> obstacles, long t0, Action<long, string> onChange)
    {
        _vehicle = vehicle;
        _t0 = t0;
        _onChange = onChange;
        DriveClock clock = vehicle.Clock;
        _stop = clock.CreateSignal();
        _done = clock.CreateSignal();
        var events = new List<(long, bool, ObstacleSpec)>();
        foreach (ObstacleSpec o in obstacles)
        {
            if (o.AppearAtMs <= 0)
            {
                vehicle.AddObstacle(o.Obstacle);
            }
            else
            {
                events.Add((ToNs(o.AppearAtMs), true, o));
            }

            if (o.DisappearAtMs is double gone)
            {
                events.Add((ToNs(gone), false, o));
            }
        }

        // Stable: events of one instant keep the file's order.
        _events = [.. events.OrderBy(e => e.Item1)];
        if (_events.Length == 0)
        {
            _done.Set();
            return;
        }

        _thread = clock.StartThread($"{vehicle.Name}.obstacles", Run);
    }

    /// <summary>Stops the thread and waits (on the clock) for it to end.</summary>
    public void Dispose()
    {
        if (Interlocked.Exchange(ref _disposed, 1) != 0)
        {
            return;
        }

        _stop.Set();
        _vehicle.Clock.Wait(_done);
        _thread?.Join();
    }

    private static long ToNs(double ms) => (long)Math.Round(ms * DriveClock.NanosecondsPerMillisecond);

    private void Run()
    {
        try
        {
            foreach ((long at, bool add, ObstacleSpec spec) in _events)
            {
                if (_vehicle.Clock.WaitUntil(_t0 + at, _stop))
                {
                    return;
                }

                Obstacle o = spec.Obstacle;
                string text;
                if (add)
                {
                    _vehicle.AddObstacle(o);
                    text = string.Create(CultureInfo.InvariantCulture, $"obstacle '{o.Name}' appears at ({o.X:0}, {o.Y:0}), radius {o.Radius:0} mm");
                }
                else
                {
                    _vehicle.RemoveObstacle(o);
                    text = string.Create(CultureInfo.InvariantCulture, $"obstacle '{o.Name}' is taken away");
                }

                _onChange(_vehicle.Clock.Timestamp - _t0, text);
            }
        }
        finally
        {
            _done.Set();
        }
    }
}
