using ClumsyCore;

namespace Clumsy.Sim.Missions;

/// <summary>
/// What a mission run records: one <see cref="TickSample"/> per control tick of every movement
/// (taken by <see cref="Wrap"/> right after each <c>MoveNext()</c>, on the loop thread), and the
/// places where something stopped the vehicle.
/// </summary>
/// <remarks>
/// Samples are structs appended to a pre-sized list under a lock held for the append only, and, once
/// <see cref="StreamTo"/> has been called, posted to the <see cref="RunLog"/> that streams them to
/// <c>run.jsonl</c> (a bounded channel's <c>TryWrite</c>: the tick never waits for the disk). No
/// allocation per tick beyond the list's occasional growth. The list stays: the plots and the summary
/// at the end need every tick, and reading them back from the file would lose them with the file (a
/// full disk) and cost a parse of it. Thread-safe.
/// </remarks>
internal sealed class RunRecorder
{
    /// <summary>Guards the lists.</summary>
    private readonly Lock _lock = new();

    /// <summary>The tick samples, in order.</summary>
    private readonly List<TickSample> _ticks = new(16_384);

    /// <summary>Where the vehicle was stopped, in order.</summary>
    private readonly List<StopMarker> _stops = [];

    /// <summary>The vehicle.</summary>
    private readonly SimulatedVehicle _vehicle;

    /// <summary>The mission's start, on the vehicle's clock.</summary>
    private readonly long _t0;

    /// <summary>Where ticks and stops are streamed to, from <see cref="StreamTo"/> until <see cref="EndStream"/>; null otherwise.</summary>
    private RunLog? _log;

    /// <summary>Creates a recorder for a mission that starts at <paramref name="t0"/>.</summary>
    /// <param name="vehicle">The vehicle.</param>
    /// <param name="t0">The mission's start, on the vehicle's clock.</param>
    public RunRecorder(SimulatedVehicle vehicle, long t0)
    {
        _vehicle = vehicle;
        _t0 = t0;
    }

    /// <summary>The mission's start, on the vehicle's clock.</summary>
    public long StartTimestamp => _t0;

    /// <summary>How many ticks were recorded.</summary>
    public int TickCount
    {
        get
        {
            lock (_lock)
            {
                return _ticks.Count;
            }
        }
    }

    /// <summary>A copy of the tick samples.</summary>
    public IReadOnlyList<TickSample> Ticks
    {
        get
        {
            lock (_lock)
            {
                return _ticks.ToArray();
            }
        }
    }

    /// <summary>A copy of the stop markers.</summary>
    public IReadOnlyList<StopMarker> Stops
    {
        get
        {
            lock (_lock)
            {
                return _stops.ToArray();
            }
        }
    }

    /// <summary>Streams every tick and stop recorded from now on to <paramref name="log"/>; called before the first DriveTask starts.</summary>
    /// <param name="log">The open run log.</param>
    public void StreamTo(RunLog log) => Volatile.Write(ref _log, log);

    /// <summary>Stops streaming (the run has ended: no DriveTask runs any more); what is recorded later stays in memory only.</summary>
    public void EndStream() => Volatile.Write(ref _log, null);

    /// <summary>Wraps a movement so that every tick of it is recorded as (<paramref name="row"/>, <paramref name="action"/>, <paramref name="phase"/>).</summary>
    /// <param name="movement">The movement (bound to the vehicle).</param>
    /// <param name="row">The row's index.</param>
    /// <param name="action">The action's index.</param>
    /// <param name="phase">What part of the action it is (<c>line</c>, <c>waitClear</c>, <c>line (resumed)</c>, …).</param>
    /// <returns>The recording movement, bound to the same vehicle.</returns>
    public IEnumerable<bool> Wrap(IEnumerable<bool> movement, int row, int action, string phase) =>
        new RecordingMovement { Pilot = _vehicle }.Wrap(this, movement, row, action, phase);

    /// <summary>Records a stop of the vehicle at its true pose now.</summary>
    /// <param name="row">The row.</param>
    /// <param name="action">The action.</param>
    /// <param name="kind">What stopped it.</param>
    /// <param name="label">A short label for the plot.</param>
    public void MarkStop(int row, int action, StopKind kind, string label)
    {
        Pose p = _vehicle.TruePose;
        var marker = new StopMarker(p.Timestamp - _t0, row, action, kind, label, p.X, p.Y, p.Heading);
        lock (_lock)
        {
            _stops.Add(marker);
        }

        Volatile.Read(ref _log)?.Post(marker);
    }

    /// <summary>Records one tick; called on the loop thread right after the movement's <c>MoveNext()</c>.</summary>
    private void Record(int row, int action, string phase, long tickStart)
    {
        SimulatedVehicleState s = _vehicle.Snapshot();
        Pose read = _vehicle.LastPoseReading;
        long lateness = 0;
        if (DriveTask.Current is { } task)
        {
            long period = DriveClock.ToNanoseconds(task.Interval);
            lateness = (tickStart - task.StartTimestamp) % period;
        }

        var sample = new TickSample(s.Timestamp - _t0, row, action, phase, s, read, lateness);
        lock (_lock)
        {
            _ticks.Add(sample);
        }

        Volatile.Read(ref _log)?.Post(sample);
    }

    /// <summary>The wrapper: a movement of its own, so that the sequence stays bound to the vehicle.</summary>
    private sealed class RecordingMovement : MovementDefinition
    {
        public IEnumerable<bool> Wrap(RunRecorder recorder, IEnumerable<bool> inner, int row, int action, string phase) =>
            Bind(ResolvePilot(), Run(recorder, inner, row, action, phase));

        private static IEnumerable<bool> Run(RunRecorder recorder, IEnumerable<bool> inner, int row, int action, string phase)
        {
            DriveClock clock = recorder._vehicle.Clock;
            using IEnumerator<bool> e = inner.GetEnumerator();
            while (true)
            {
                long start = clock.Timestamp;
                bool more;
                try
                {
                    more = e.MoveNext();
                }
                catch
                {
                    recorder.Record(row, action, phase, start); // the tick that threw is a tick too
                    throw;
                }

                recorder.Record(row, action, phase, start);
                if (!more)
                {
                    yield break;
                }

                yield return e.Current;
            }
        }
    }
}
