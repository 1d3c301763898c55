using ClumsyCore;

namespace Clumsy.Sim;

/// <summary>
/// Samples a <see cref="SimulatedVehicle"/>'s true state at a fixed period on its own thread, which
/// takes part in the vehicle's clock: on a <see cref="VirtualClock"/> the samples fall exactly on
/// <c>start, start + period, …</c> and reading them does not change the run.
/// </summary>
/// <remarks>Dispose it to stop sampling; <see cref="Samples"/> stays readable afterwards. Thread-safe.</remarks>
public sealed class TrajectoryRecorder : IDisposable
{
    private readonly Lock _lock = new();
    private readonly List<SimulatedVehicleState> _samples = [];
    private readonly SimulatedVehicle _vehicle;
    private readonly DriveClock _clock;
    private readonly long _periodNs;
    private readonly ClockSignal _stop;
    private readonly ClockSignal _done;
    private readonly Thread _thread;
    private int _disposed;

    /// <summary>Starts sampling now.</summary>
    /// <param name="vehicle">The vehicle to sample.</param>
    /// <param name="period">The sampling period; 10 µs – 10 s.</param>
    /// <exception cref="ArgumentNullException"><paramref name="vehicle"/> is null.</exception>
    /// <exception cref="ArgumentOutOfRangeException"><paramref name="period"/> out of range.</exception>
    public TrajectoryRecorder(SimulatedVehicle vehicle, TimeSpan period)
    {
        ArgumentNullException.ThrowIfNull(vehicle);
        if (period < TimeSpan.FromMicroseconds(10) || period > TimeSpan.FromSeconds(10))
        {
            throw new ArgumentOutOfRangeException(nameof(period), period, "The sampling period must be between 10 µs and 10 s.");
        }

        _vehicle = vehicle;
        _clock = vehicle.Clock;
        _periodNs = DriveClock.ToNanoseconds(period);
        _stop = _clock.CreateSignal();
        _done = _clock.CreateSignal();
        _thread = _clock.StartThread($"{vehicle.Name}.recorder", Run);
    }

    /// <summary>The samples so far, oldest first.</summary>
    public IReadOnlyList<SimulatedVehicleState> Samples
    {
        get
        {
            lock (_lock)
            {
                return _samples.ToArray();
            }
        }
    }

    /// <summary>Stops sampling and waits (on the clock) for the sampling thread to end.</summary>
    public void Dispose()
    {
        if (Interlocked.Exchange(ref _disposed, 1) != 0)
        {
            return;
        }

        _stop.Set();
        _clock.Wait(_done);
        _thread.Join();
    }

    private void Run()
    {
        try
        {
            long next = _clock.Timestamp;
            while (!_stop.IsSet)
            {
                SimulatedVehicleState s = _vehicle.Snapshot();
                lock (_lock)
                {
                    _samples.Add(s);
                }

                next += _periodNs;
                if (_clock.WaitUntil(next, _stop))
                {
                    break;
                }
            }
        }
        finally
        {
            _done.Set();
        }
    }
}
