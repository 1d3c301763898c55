using System.Diagnostics;
using System.Globalization;
using System.Text.Json;

namespace Clumsy.Dashboard;

/// <summary>
/// A timeline the page can scrub: a replay's position, played or held. Given to
/// <see cref="DashboardServer.SetTimeline"/>, it adds a play/pause button and a slider to the page
/// (<c>POST /api/timeline/{play|pause|seek}</c>, <c>seek?t=SECONDS</c>).
/// </summary>
/// <remarks>Every member may be called from any thread.</remarks>
public interface IDashboardTimeline
{
    /// <summary>How long the timeline is.</summary>
    TimeSpan Duration { get; }

    /// <summary>Where it is now.</summary>
    TimeSpan Position { get; }

    /// <summary>Whether it moves on by itself (at the wall clock's speed).</summary>
    bool Playing { get; }

    /// <summary>Goes to <paramref name="position"/> (clamped to the timeline).</summary>
    /// <param name="position">Where to.</param>
    void Seek(TimeSpan position);

    /// <summary>Moves on from where it is (from the start once it reached the end).</summary>
    void Play();

    /// <summary>Holds where it is.</summary>
    void Pause();
}

/// <summary>
/// A finished run's <c>run.jsonl</c> on the dashboard: the vehicle at each recorded tick, scrubbed
/// with the page's slider or played at the wall clock's speed. The whole driven path is the scene's
/// path (so the trail shows the part up to the position).
/// </summary>
/// <remarks>
/// <para><b>Format.</b> One JSON object per line; a line is used when it has numbers <c>x</c> and
/// <c>y</c> (mm) and a time (<c>timeMs</c>, or <c>t</c> in seconds); <c>heading</c>, <c>speed</c>,
/// <c>cmdSpeed</c>, <c>steering</c>, <c>cmdAngle</c>, <c>row</c>, <c>action</c>, <c>phase</c> are read
/// when present. Every other line (a header record, a summary, a line that is not JSON) is skipped, so
/// later versions of the log, which add records and fields, still replay.</para>
/// <para><b>Threads.</b> Thread-safe.</para>
/// </remarks>
public sealed class RunLogReplay : DashboardVehicle, IDashboardTimeline
{
    private readonly Sample[] _samples;
    private readonly int[] _rows;
    private readonly Lock _lock = new();
    private TimeSpan _at;
    private long _playingSince;
    private bool _playing;

    private RunLogReplay(string id, string source, Sample[] samples, int skipped)
        : base(id)
    {
        _samples = samples;
        Source = source;
        SkippedLines = skipped;
        _rows = [.. samples.Select(s => s.Row).Distinct().Order()];
        Duration = samples.Length == 0 ? TimeSpan.Zero : TimeSpan.FromMilliseconds(samples[^1].TimeMs - samples[0].TimeMs);
    }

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
        int skipped = 0;
        foreach (string line in File.ReadLines(path))
        {
            if (TryParse(line, out Sample s))
            {
                samples.Add(s);
            }
            else if (line.Length > 0)
            {
                skipped++;
            }
        }

        if (samples.Count == 0)
        {
            throw new InvalidDataException($"{path} has no tick record (a line with x and y): it is not a run.jsonl.");
        }

        samples.Sort((a, b) => a.TimeMs.CompareTo(b.TimeMs));
        return new RunLogReplay(id, path, [.. samples], skipped);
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
        Sample s = _samples[IndexAt(at)];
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
        };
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

    private static bool TryParse(string line, out Sample sample)
    {
        sample = default;
        if (line.Length == 0 || line[0] != '{')
        {
            return false;
        }

        try
        {
            using var doc = JsonDocument.Parse(line);
            JsonElement e = doc.RootElement;
            if (!Number(e, "x", out double x) || !Number(e, "y", out double y))
            {
                return false;
            }

            double timeMs;
            if (!Number(e, "timeMs", out timeMs))
            {
                if (!Number(e, "t", out double seconds))
                {
                    return false;
                }

                timeMs = seconds * 1000;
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
                Number(e, "row", out double row) ? (int)row : 0,
                Number(e, "action", out double action) ? (int)action : 0,
                e.TryGetProperty("phase", out JsonElement p) && p.ValueKind == JsonValueKind.String ? p.GetString()! : string.Empty);
            return double.IsFinite(x) && double.IsFinite(y) && double.IsFinite(timeMs);
        }
        catch (JsonException)
        {
            return false;
        }
    }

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

    private readonly record struct Sample(double TimeMs, double X, double Y, double Heading, double Speed, double CmdSpeed, double Steering, double CmdAngle, int Row, int Action, string Phase);
}
