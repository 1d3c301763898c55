using System.Diagnostics;
using System.Globalization;
using System.Text;
using ClumsyCore;

namespace Clumsy.Sim.Missions;

/// <summary>
/// The live progress display of a mission run: a line per row and action transition (from the
/// queue's <see cref="SimpleAgvInterface.Changed"/> events) and a status — row, action, position,
/// speed, tick lateness p99 — sampled from a thread of its own on the vehicle's clock, never from the
/// control loop. <see cref="ProgressMode.Live"/> redraws one status line in place (carriage return)
/// at most five times a second of wall time; <see cref="ProgressMode.Plain"/> prints the status as a
/// plain line every five seconds of mission time.
/// </summary>
/// <remarks>Writes to the output under a lock; dispose it to stop the sampler and clear the status line.</remarks>
internal sealed class ProgressReporter : IDisposable
{
    /// <summary>How often the sampler looks, mission time.</summary>
    private static readonly TimeSpan s_samplePeriod = TimeSpan.FromMilliseconds(100);

    /// <summary>Plain mode: a status line every this much mission time.</summary>
    private static readonly long s_plainEveryNs = DriveClock.ToNanoseconds(TimeSpan.FromSeconds(5));

    /// <summary>Live mode: at most one redraw per this much wall time.</summary>
    private static readonly TimeSpan s_liveEvery = TimeSpan.FromMilliseconds(200);

    /// <summary>Guards the output and the live line.</summary>
    private readonly Lock _lock = new();

    /// <summary>Where to write.</summary>
    private readonly TextWriter _output;

    /// <summary>How to show progress.</summary>
    private readonly ProgressMode _mode;

    /// <summary>The vehicle.</summary>
    private readonly SimulatedVehicle _vehicle;

    /// <summary>What runs now.</summary>
    private readonly MissionExecutor _executor;

    /// <summary>The mission start.</summary>
    private readonly long _t0;

    /// <summary>How many rows the mission has.</summary>
    private readonly int _rowCount;

    /// <summary>The widest live line, characters.</summary>
    private readonly int _width;

    /// <summary>Wall time since the last live redraw.</summary>
    private readonly Stopwatch _sinceDraw = Stopwatch.StartNew();

    /// <summary>Set to end the sampler.</summary>
    private readonly ClockSignal _stop;

    /// <summary>Set by the sampler as its last act.</summary>
    private readonly ClockSignal _done;

    /// <summary>The sampler thread.</summary>
    private readonly Thread? _sampler;

    /// <summary>The length of the live line now on screen (0: none).</summary>
    private int _liveLength;

    /// <summary>The last lateness p99 seen, ns (kept between tasks).</summary>
    private long _lastP99Ns;

    /// <summary>Whether it has been disposed.</summary>
    private int _disposed;

    /// <summary>Starts the display.</summary>
    /// <param name="output">Where to write.</param>
    /// <param name="mode">How.</param>
    /// <param name="vehicle">The vehicle to sample.</param>
    /// <param name="executor">The executor, for what runs now.</param>
    /// <param name="t0">The mission start.</param>
    /// <param name="rowCount">How many rows.</param>
    /// <param name="width">The terminal's width, for <see cref="ProgressMode.Live"/>.</param>
    public ProgressReporter(TextWriter output, ProgressMode mode, SimulatedVehicle vehicle, MissionExecutor executor, long t0, int rowCount, int width)
    {
        _output = output;
        _mode = mode;
        _vehicle = vehicle;
        _executor = executor;
        _t0 = t0;
        _rowCount = rowCount;
        _width = Math.Clamp(width, 40, 400);
        _stop = vehicle.Clock.CreateSignal();
        _done = vehicle.Clock.CreateSignal();
        if (mode == ProgressMode.None)
        {
            _done.Set();
            return;
        }

        _sampler = vehicle.Clock.StartThread($"{vehicle.Name}.progress", Sample);
    }

    /// <summary>The queue's event handler: one line per row or action transition.</summary>
    /// <param name="sender">The queue.</param>
    /// <param name="e">The event.</param>
    public void OnQueueChanged(object? sender, QueueEvent e)
    {
        ArgumentNullException.ThrowIfNull(e);
        if (e.State == QueueItemState.Waiting)
        {
            return;
        }

        QueueRowInfo row = e.Row;
        string text;
        if (e.ActionIndex < 0)
        {
            text = e.State switch
            {
                QueueItemState.Running => $"row {row.Index} '{row.Name}' started",
                QueueItemState.Skipped => $"row {row.Index} '{row.Name}' skipped: {row.SkipReason}",
                QueueItemState.Failed => $"row {row.Index} '{row.Name}' Failed after {row.Duration.TotalSeconds:0.00} s",
                _ => $"row {row.Index} '{row.Name}' {e.State} after {row.Duration.TotalSeconds:0.00} s",
            };
        }
        else
        {
            string action = $"  action {e.ActionIndex} '{row.Actions[e.ActionIndex].Name}'";
            text = e.State switch
            {
                QueueItemState.Running => $"{action} started",
                QueueItemState.Failed => $"{action} Failed: {row.exception?.GetType().Name}: {row.exception?.Message}",
                _ => $"{action} {e.State}",
            };
        }

        Line(e.Timestamp - _t0, text);
    }

    /// <summary>Prints an event line (an obstacle appearing, …).</summary>
    /// <param name="sinceStartNs">Mission time of the event.</param>
    /// <param name="text">What happened.</param>
    public void Line(long sinceStartNs, string text)
    {
        if (_mode == ProgressMode.None)
        {
            return;
        }

        string line = string.Create(CultureInfo.InvariantCulture, $"[{sinceStartNs / 1e9,8:0.00} s] {text}");
        lock (_lock)
        {
            ClearLiveUnderLock();
            _output.WriteLine(line);
        }
    }

    /// <summary>Stops the sampler and clears the live line.</summary>
    public void Dispose()
    {
        if (Interlocked.Exchange(ref _disposed, 1) != 0)
        {
            return;
        }

        _stop.Set();
        _vehicle.Clock.Wait(_done);
        _sampler?.Join();
        lock (_lock)
        {
            ClearLiveUnderLock();
            _output.Flush();
        }
    }

    private void Sample()
    {
        try
        {
            DriveClock clock = _vehicle.Clock;
            long next = clock.Timestamp;
            long lastPlain = 0;
            long period = DriveClock.ToNanoseconds(s_samplePeriod);
            while (true)
            {
                next += period;
                if (clock.WaitUntil(next, _stop))
                {
                    return;
                }

                long now = clock.Timestamp - _t0;
                if (_mode == ProgressMode.Plain)
                {
                    if (now - lastPlain >= s_plainEveryNs)
                    {
                        lastPlain = now;
                        Line(now, Status(now, plain: true));
                    }
                }
                else if (_sinceDraw.Elapsed >= s_liveEvery)
                {
                    _sinceDraw.Restart();
                    DrawLive(Status(now, plain: false));
                }
            }
        }
        finally
        {
            _done.Set();
        }
    }

    /// <summary>The status: row, action, position, speed, lateness p99.</summary>
    private string Status(long sinceStartNs, bool plain)
    {
        SimulatedVehicleState s = _vehicle.Snapshot();
        if (_vehicle.CurrentTask is { } task)
        {
            LatencySummary lateness = task.Statistics.Lateness;
            if (lateness.Count > 0)
            {
                _lastP99Ns = lateness.P99Ns;
            }
        }

        ProgressPoint? at = _executor.Current;
        var sb = new StringBuilder();
        if (!plain)
        {
            sb.Append(CultureInfo.InvariantCulture, $"{sinceStartNs / 1e9,7:0.0} s  ");
        }

        if (at is null)
        {
            sb.Append("between rows");
        }
        else
        {
            sb.Append(CultureInfo.InvariantCulture, $"row {at.Row}/{_rowCount - 1} '{at.RowName}' · action {at.Action} [{at.Phase}]");
        }

        sb.Append(CultureInfo.InvariantCulture, $" · x {s.X,6:0} y {s.Y,6:0} mm · {s.Speed,5:0} mm/s · lateness p99 {MissionSummary.Us(_lastP99Ns)}");
        return sb.ToString();
    }

    private void DrawLive(string status)
    {
        if (status.Length > _width - 1)
        {
            status = status[..(_width - 1)];
        }

        lock (_lock)
        {
            _output.Write('\r');
            _output.Write(status);
            if (_liveLength > status.Length)
            {
                _output.Write(new string(' ', _liveLength - status.Length));
            }

            _liveLength = status.Length;
            _output.Flush();
        }
    }

    private void ClearLiveUnderLock()
    {
        if (_liveLength == 0)
        {
            return;
        }

        _output.Write('\r');
        _output.Write(new string(' ', _liveLength));
        _output.Write('\r');
        _liveLength = 0;
    }
}
