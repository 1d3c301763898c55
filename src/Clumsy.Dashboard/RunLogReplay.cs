using System.Diagnostics;
using System.Globalization;
using System.Text.Json;

namespace Clumsy.Dashboard;

/// <summary>
/// A finished run's <c>run.jsonl</c> on the dashboard: the vehicle at each recorded tick, scrubbed
/// with the page's slider or played at the wall clock's speed. The whole driven path is the scene's
/// path (so the trail shows the part up to the position).
/// </summary>
/// <remarks>
/// <para><b>Format.</b> One JSON object per line; a line is used when it has numbers <c>x</c> and
/// <c>y</c> (mm) and a time (<c>timeMs</c>, or <c>t</c> in seconds); <c>heading</c>, <c>speed</c>,
/// <c>cmdSpeed</c>, <c>steering</c>, <c>cmdAngle</c>, <c>row</c>, <c>action</c>, <c>phase</c> and
/// <c>latenessUs</c> (the page's tick statistics up to the position: count, overruns, p50/p99/max) are read
/// when present. A <c>stop</c> record (<c>kind</c>, <c>label</c>, <c>x</c>, <c>y</c>) is a stop mark from its
/// time on. Every other line (a header or end record, a line that is not JSON) is skipped, so later
/// versions of the log, which add records and fields, still replay.</para>
/// <para><b>Threads.</b> Thread-safe.</para>
/// </remarks>
public sealed class RunLogReplay : DashboardVehicle, IDashboardTimeline
{
    /// <summary>Samples between two saved histograms of <see cref="_checkpoints"/>.</summary>
    private const int CheckpointEvery = 512;

    /// <summary>Lateness buckets: 0 for no lateness, then four per doubling from 1 ns (as fine as the engine's own histogram).</summary>
    private const int Buckets = 1 + (4 * 64);

    private readonly Sample[] _samples;
    private readonly int[] _rows;
    private readonly DashboardStop[] _stops;

    /// <summary>The lateness histogram of the samples before index k·<see cref="CheckpointEvery"/>, for each k.</summary>
    private readonly int[][] _checkpoints;

    /// <summary>The worst lateness up to each sample, ns.</summary>
    private readonly long[] _maxUpTo;

    /// <summary>How many ticks up to each sample started an interval or more late.</summary>
    private readonly int[] _overrunsUpTo;

    /// <summary>How many samples up to each one carry a lateness.</summary>
    private readonly int[] _timedUpTo;
    private readonly Lock _lock = new();
    private int _lastCaptured = -1;
    private TimeSpan _at;
    private long _playingSince;
    private bool _playing;

    private RunLogReplay(string id, string source, Sample[] samples, DashboardStop[] stops, int skipped)
        : base(id)
    {
        _samples = samples;
        _stops = stops;
        Source = source;
        SkippedLines = skipped;
        _rows = [.. samples.Select(s => s.Row).Distinct().Order()];
        Duration = samples.Length == 0 ? TimeSpan.Zero : TimeSpan.FromMilliseconds(samples[^1].TimeMs - samples[0].TimeMs);

        // The tick interval, for overruns: the most common step between two ticks.
        double interval = samples.Zip(samples.Skip(1), (a, b) => Math.Round(b.TimeMs - a.TimeMs, 3)).Where(d => d > 0)
            .GroupBy(d => d).OrderByDescending(g => g.Count()).Select(g => g.Key).FirstOrDefault();
        long intervalNs = interval > 0 ? (long)(interval * 1e6) : long.MaxValue;
        _checkpoints = new int[(samples.Length / CheckpointEvery) + 1][];
        _maxUpTo = new long[samples.Length];
        _overrunsUpTo = new int[samples.Length];
        _timedUpTo = new int[samples.Length];
        var histogram = new int[Buckets];
        long max = 0;
        int overruns = 0;
        int timed = 0;
        for (int i = 0; i < samples.Length; i++)
        {
            if (i % CheckpointEvery == 0)
            {
                _checkpoints[i / CheckpointEvery] = (int[])histogram.Clone();
            }

            if (samples[i].LatenessNs is long ns)
            {
                histogram[Bucket(ns)]++;
                max = Math.Max(max, ns);
                overruns += ns >= intervalNs ? 1 : 0;
                timed++;
            }

            _maxUpTo[i] = max;
            _overrunsUpTo[i] = overruns;
            _timedUpTo[i] = timed;
        }
    }

    /// <summary>How many stop records it has (where and why the vehicle stopped).</summary>
    public int StopCount => _stops.Length;

    /// <summary>The file replayed.</summary>
    public string Source { get; }

    /// <summary>How many ticks it has.</summary>
    public int SampleCount => _samples.Length;

    /// <summary>How many lines were skipped (no x/y: header and other records, or not JSON).</summary>
    public int SkippedLines { get; }

    /// <inheritdoc/>
    public TimeSpan Duration { get; }

    /// <inheritdoc/>
    public TimeSpan Position
    {
        get
        {
            lock (_lock)
            {
                return PositionLocked();
            }
        }
    }

    /// <inheritdoc/>
    public bool Playing
    {
        get
        {
            lock (_lock)
            {
                _ = PositionLocked(); // stops at the end
                return _playing;
            }
        }
    }

    /// <summary>Reads a <c>run.jsonl</c>.</summary>
    /// <param name="path">The file.</param>
    /// <param name="id">The vehicle's id on the page. Default <c>replay</c>.</param>
    /// <returns>The replay, held at its start.</returns>
    /// <exception cref="ArgumentNullException"><paramref name="path"/> or <paramref name="id"/> is null.</exception>
    /// <exception cref="IOException">The file cannot be read.</exception>
    /// <exception cref="InvalidDataException">It has no tick (no line with x and y).</exception>
    public static RunLogReplay Load(string path, string id = "replay")
    {
        ArgumentNullException.ThrowIfNull(path);
        ArgumentNullException.ThrowIfNull(id);
        var samples = new List<Sample>();
        var stops = new List<(double TimeMs, double X, double Y, string Why, string Task)>();
        int skipped = 0;
        foreach (string line in File.ReadLines(path))
        {
            switch (TryParse(line, out Sample s, out (double TimeMs, double X, double Y, string Why, string Task) stop))
            {
                case Record.Tick:
                    samples.Add(s);
                    break;
                case Record.Stop:
                    stops.Add(stop);
                    break;
                default:
                    skipped += line.Length > 0 ? 1 : 0;
                    break;
            }
        }

        if (samples.Count == 0)
        {
            throw new InvalidDataException($"{path} has no tick record (a line with x and y): it is not a run.jsonl.");
        }

        samples.Sort((a, b) => a.TimeMs.CompareTo(b.TimeMs));
        double t0 = samples[0].TimeMs;
        DashboardStop[] marks = [.. stops.OrderBy(m => m.TimeMs).Select(m => new DashboardStop((m.TimeMs - t0) / 1000, m.X, m.Y, m.Why, m.Task))];
        return new RunLogReplay(id, path, [.. samples], marks, skipped);
    }

    /// <inheritdoc/>
    public void Seek(TimeSpan position)
    {
        lock (_lock)
        {
            _at = position < TimeSpan.Zero ? TimeSpan.Zero : position > Duration ? Duration : position;
            _playingSince = Stopwatch.GetTimestamp();
        }
    }

    /// <inheritdoc/>
    public void Play()
    {
        lock (_lock)
        {
            _at = PositionLocked();
            if (_at >= Duration)
            {
                _at = TimeSpan.Zero;
            }

            _playingSince = Stopwatch.GetTimestamp();
            _playing = true;
        }
    }

    /// <inheritdoc/>
    public void Pause()
    {
        lock (_lock)
        {
            _at = PositionLocked();
            _playing = false;
        }
    }

    /// <inheritdoc/>
    public override VehicleFrame Capture()
    {
        TimeSpan at = Position;
        int index = IndexAt(at);
        Sample s = _samples[index];
        var rows = new DashboardRow[_rows.Length];
        for (int i = 0; i < rows.Length; i++)
        {
            int r = _rows[i];
            string state = r < s.Row ? "Done" : r == s.Row ? "Running" : "Waiting";
            rows[i] = new DashboardRow(r, string.Create(CultureInfo.InvariantCulture, $"row {r}"), state, [], null);
        }

        return new VehicleFrame
        {
            Time = TimeSpan.FromMilliseconds(s.TimeMs),
            ClockTimestamp = (long)(s.TimeMs * 1e6),
            X = s.X,
            Y = s.Y,
            Heading = s.Heading,
            Speed = s.Speed,
            CommandedSpeed = s.CmdSpeed,
            SteeringAngle = s.Steering,
            CommandedSteeringAngle = s.CmdAngle,
            State = Playing ? "replaying" : "replay held",
            Activity = string.Create(CultureInfo.InvariantCulture, $"row {s.Row}, action {s.Action} ({s.Phase})"),
            Remark = null,
            Rows = rows,
            Ticks = TicksUpTo(index),
            Stops = [.. _stops.TakeWhile(m => m.Time <= at.TotalSeconds + 1e-9)],
        };
    }

    /// <summary>The tick statistics of the run up to sample <paramref name="index"/>, as the live page had them then; null for a log without lateness.</summary>
    private DashboardTicks? TicksUpTo(int index)
    {
        int previous = Interlocked.Exchange(ref _lastCaptured, index);
        if (_timedUpTo[index] == 0)
        {
            return null;
        }

        int[] histogram = (int[])_checkpoints[index / CheckpointEvery].Clone();
        for (int i = index / CheckpointEvery * CheckpointEvery; i <= index; i++)
        {
            if (_samples[i].LatenessNs is long ns)
            {
                histogram[Bucket(ns)]++;
            }
        }

        // The window since the previous frame: the ticks passed over (or, after a jump back, this one).
        long? window = null;
        for (int i = previous >= 0 && previous < index ? previous + 1 : index; i <= index; i++)
        {
            if (_samples[i].LatenessNs is long ns && (window is null || ns > window))
            {
                window = ns;
            }
        }

        int count = _timedUpTo[index];
        return new DashboardTicks(count, _overrunsUpTo[index], UpperBound(histogram, count, 0.5), UpperBound(histogram, count, 0.99), _maxUpTo[index], window);
    }

    private static int Bucket(long ns) => ns <= 0 ? 0 : Math.Min(Buckets - 1, 1 + (int)Math.Floor(4 * Math.Log2(ns)));

    /// <summary>The upper bound of the bucket where the share <paramref name="q"/> of <paramref name="count"/> ticks is reached, ns.</summary>
    private static long UpperBound(int[] histogram, int count, double q)
    {
        long rank = (long)Math.Ceiling(q * count);
        long seen = 0;
        for (int b = 0; b < histogram.Length; b++)
        {
            seen += histogram[b];
            if (seen >= rank)
            {
                return b == 0 ? 0 : (long)Math.Ceiling(Math.Pow(2, b / 4.0));
            }
        }

        return 0;
    }

    /// <inheritdoc/>
    public override VehicleScene CaptureScene()
    {
        // The whole path driven, thinned to about one point per 50 mm.
        var points = new List<(double X, double Y)>();
        foreach (Sample s in _samples)
        {
            if (points.Count == 0 || Math.Abs(points[^1].X - s.X) + Math.Abs(points[^1].Y - s.Y) >= 50)
            {
                points.Add((s.X, s.Y));
            }
        }

        return new VehicleScene { Paths = [new DashboardPath("driven (whole run)", points, Dashed: true)] };
    }

    /// <inheritdoc/>
    public override DashboardCommandResult Execute(DashboardCommand command)
    {
        switch (command)
        {
            case DashboardCommand.Pause:
                Pause();
                return new DashboardCommandResult(true, "replay held");
            case DashboardCommand.Resume:
                Play();
                return new DashboardCommandResult(true, "replay playing");
            default:
                return new DashboardCommandResult(false, "a replay of a finished run: nothing to stop");
        }
    }

    private TimeSpan PositionLocked()
    {
        if (!_playing)
        {
            return _at;
        }

        TimeSpan at = _at + Stopwatch.GetElapsedTime(_playingSince);
        if (at >= Duration)
        {
            _at = Duration;
            _playing = false;
            return Duration;
        }

        return at;
    }

    /// <summary>The last sample at or before <paramref name="at"/> from the start.</summary>
    private int IndexAt(TimeSpan at)
    {
        double t = _samples[0].TimeMs + at.TotalMilliseconds;
        int lo = 0;
        int hi = _samples.Length - 1;
        while (lo < hi)
        {
            int mid = (lo + hi + 1) / 2;
            if (_samples[mid].TimeMs <= t)
            {
                lo = mid;
            }
            else
            {
                hi = mid - 1;
            }
        }

        return lo;
    }

    private enum Record
    {
        Other,
        Tick,
        Stop,
    }

    /// <summary>
    /// A tick (<c>record</c> <c>tick</c>, or no <c>record</c> at all as in the first format) or a stop
    /// record; anything else (a header, an end, a later kind, a line that is not JSON) is other.
    /// </summary>
    private static Record TryParse(string line, out Sample sample, out (double TimeMs, double X, double Y, string Why, string Task) stop)
    {
        sample = default;
        stop = default;
        if (line.Length == 0 || line[0] != '{')
        {
            return Record.Other;
        }

        try
        {
            using var doc = JsonDocument.Parse(line);
            JsonElement e = doc.RootElement;
            string? record = e.ValueKind == JsonValueKind.Object && e.TryGetProperty("record", out JsonElement r) && r.ValueKind == JsonValueKind.String ? r.GetString() : null;
            if (record is not (null or "tick" or "stop") || !Number(e, "x", out double x) || !Number(e, "y", out double y))
            {
                return Record.Other;
            }

            double timeMs;
            if (!Number(e, "timeMs", out timeMs))
            {
                if (!Number(e, "t", out double seconds))
                {
                    return Record.Other;
                }

                timeMs = seconds * 1000;
            }

            if (!(double.IsFinite(x) && double.IsFinite(y) && double.IsFinite(timeMs)))
            {
                return Record.Other;
            }

            int row = Number(e, "row", out double rowNumber) ? (int)rowNumber : 0;
            int action = Number(e, "action", out double actionNumber) ? (int)actionNumber : 0;
            if (record == "stop")
            {
                string kind = Text(e, "kind") ?? "stopped";
                string? label = Text(e, "label");
                stop = (timeMs, x, y, label is null ? kind : $"{kind}: {label}", string.Create(CultureInfo.InvariantCulture, $"row {row}.{action}"));
                return Record.Stop;
            }

            sample = new Sample(
                timeMs,
                x,
                y,
                Number(e, "heading", out double h) ? h : 0,
                Number(e, "speed", out double v) ? v : 0,
                Number(e, "cmdSpeed", out double cv) ? cv : 0,
                Number(e, "steering", out double st) ? st : 0,
                Number(e, "cmdAngle", out double ca) ? ca : 0,
                row,
                action,
                Text(e, "phase") ?? string.Empty,
                Number(e, "latenessUs", out double lateUs) && double.IsFinite(lateUs) && lateUs >= 0 ? (long)Math.Round(lateUs * 1e3) : null);
            return Record.Tick;
        }
        catch (JsonException)
        {
            return Record.Other;
        }
    }

    private static string? Text(JsonElement e, string name) =>
        e.TryGetProperty(name, out JsonElement t) && t.ValueKind == JsonValueKind.String ? t.GetString() : null;

    private static bool Number(JsonElement e, string name, out double value)
    {
        if (e.ValueKind == JsonValueKind.Object && e.TryGetProperty(name, out JsonElement n) && n.ValueKind == JsonValueKind.Number)
        {
            value = n.GetDouble();
            return true;
        }

        value = 0;
        return false;
    }

    private readonly record struct Sample(double TimeMs, double X, double Y, double Heading, double Speed, double CmdSpeed, double Steering, double CmdAngle, int Row, int Action, string Phase, long? LatenessNs);
}
