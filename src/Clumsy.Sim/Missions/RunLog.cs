using System.Diagnostics;
using System.Globalization;
using System.Reflection;
using System.Text.Encodings.Web;
using System.Text.Json;
using System.Threading.Channels;
using ClumsyCore;

namespace Clumsy.Sim.Missions;

/// <summary>
/// Streams <c>run.jsonl</c> to disk while the mission runs: a <c>header</c> record written when the
/// file is opened (before anything moves), then one <c>tick</c> record per control tick and one
/// <c>stop</c> record per stop of the vehicle as they happen, then an <c>end</c> record when the run
/// has ended. Every line is one JSON object; its <c>record</c> field says which kind it is.
/// </summary>
/// <remarks>
/// <para><b>The tick path never waits for the disk.</b> <see cref="Post(in TickSample)"/> puts a
/// struct into a bounded channel with <c>TryWrite</c> (no allocation once the channel's ring has grown
/// to its working size) and returns; a dedicated writer thread takes the entries out, computes each
/// tick's <c>xtrack</c> from the <see cref="PlannedPath"/> (a pure function of the mission, so it can be
/// done here, away from the loop), serialises the lines with a <see cref="Utf8JsonWriter"/> into a
/// buffered <see cref="FileStream"/> and flushes it to the operating system at least every
/// <see cref="FlushInterval"/> (a crash of the process loses at most that much). If the writer falls
/// behind by more than the channel holds, entries are dropped and counted (<see cref="Dropped"/>, in
/// the <c>end</c> record and the summary) rather than make a tick wait.</para>
/// <para><b>Virtual time waits instead.</b> On a virtual clock nothing real is timed: a participant
/// that waits outside the clock holds virtual time still, so a full channel makes the tick wait for
/// room (no tick is late for it, in mission time) and nothing is ever dropped — the same seed then
/// still gives the same ticks byte for byte.</para>
/// <para><b>Keys of a tick record</b> (see <see cref="Fields"/>, also written into the header):
/// <c>record</c>, <c>timeMs</c>, <c>row</c>, <c>action</c>, <c>phase</c>, <c>x</c>, <c>y</c>,
/// <c>heading</c> (the true pose), <c>readX</c>, <c>readY</c>, <c>readHeading</c> (the last pose a
/// movement read), <c>cmdSpeed</c>, <c>cmdAngle</c>, <c>speed</c>, <c>steering</c>,
/// <c>latenessUs</c>, <c>xtrack</c>. Values are rounded to µm, µrad and ns; in virtual time the same
/// run gives the same tick, stop and end lines byte for byte (the header differs in its start time).</para>
/// <para>Thread-safe: posting from any thread; <see cref="Drain"/>, <see cref="WriteEnd"/> and
/// <see cref="Dispose"/> from the runner's.</para>
/// </remarks>
internal sealed class RunLog : IDisposable
{
    /// <summary>The format's version, in the header: 2 since the header, stop and end records and the <c>read*</c> names (1 had tick lines only, with <c>measX</c>…).</summary>
    public const int FormatVersion = 2;

    /// <summary>How many entries the channel holds by default: at a 10 ms tick, 80 s of ticks the writer may fall behind by.</summary>
    public const int DefaultCapacity = 8192;

    /// <summary>The writer thread flushes the file at least this often while it has written something.</summary>
    public static readonly TimeSpan FlushInterval = TimeSpan.FromMilliseconds(200);

    /// <summary>Every field of the tick and stop records: name, unit, meaning. Written into the header as <c>units</c> and <c>fields</c>.</summary>
    public static readonly IReadOnlyList<(string Name, string Unit, string Meaning)> Fields =
    [
        ("record", "text", "the kind of record: header, tick, stop or end"),
        ("timeMs", "ms", "mission time since the start: for a tick, when the state was taken (right after the tick's MoveNext())"),
        ("row", "index", "the mission row"),
        ("action", "index", "the action within the row"),
        ("phase", "text", "the part of the action (line, waitClear, line (resumed), ...)"),
        ("x", "mm", "true X of the rear-axle centre"),
        ("y", "mm", "true Y of the rear-axle centre"),
        ("heading", "rad", "true heading"),
        ("readX", "mm", "X of the last pose a movement read (ReadPose, with the localisation's noise and lag)"),
        ("readY", "mm", "Y of the last pose a movement read"),
        ("readHeading", "rad", "heading of the last pose a movement read"),
        ("cmdSpeed", "mm/s", "the wheel speed commanded"),
        ("cmdAngle", "rad", "the steering angle commanded"),
        ("speed", "mm/s", "the actual wheel speed"),
        ("steering", "rad", "the actual steering angle"),
        ("latenessUs", "us", "how late the tick started against its deadline t0 + k*P"),
        ("xtrack", "mm", "signed distance of the true pose from the planned path, left of the direction of travel positive"),
        ("kind", "text", "stop records: what stopped the vehicle (condition, stopped, faulted)"),
        ("label", "text", "stop records: a short label (the condition's type, watchdog, exception, ...)"),
    ];

    /// <summary>The JSON writer's options: compact, UTF-8 as it is (µ, °, names in any script).</summary>
    private static readonly JsonWriterOptions s_json = new() { Indented = false, Encoder = JavaScriptEncoder.UnsafeRelaxedJsonEscaping };

    /// <summary>Ticks and stops on their way to the writer thread.</summary>
    private readonly Channel<RunEntry> _channel;

    /// <summary>The file.</summary>
    private readonly FileStream _file;

    /// <summary>Serialises one record at a time into <see cref="_file"/>.</summary>
    private readonly Utf8JsonWriter _json;

    /// <summary>For each tick's <c>xtrack</c>.</summary>
    private readonly PlannedPath _plan;

    /// <summary>Whether a full channel makes the poster wait (virtual time) rather than drop.</summary>
    private readonly bool _waitWhenFull;

    /// <summary>The writer thread.</summary>
    private readonly Thread _thread;

    /// <summary>Entries that did not fit into the channel.</summary>
    private long _dropped;

    /// <summary>Tick records written (writer thread, then the runner's after <see cref="Drain"/>).</summary>
    private long _ticksWritten;

    /// <summary>Stop records written.</summary>
    private long _stopsWritten;

    /// <summary>The first write that failed; nothing more is written after it (the entries are still taken out of the channel).</summary>
    private Exception? _failure;

    /// <summary>Set once the channel was completed and the writer thread joined.</summary>
    private bool _drained;

    /// <summary>Set once the file is closed.</summary>
    private bool _closed;

    private RunLog(string path, FileStream file, PlannedPath plan, bool waitWhenFull, int capacity)
    {
        Path = path;
        _file = file;
        _json = new Utf8JsonWriter(file, s_json);
        _plan = plan;
        _waitWhenFull = waitWhenFull;
        Capacity = capacity;
        _channel = Channel.CreateBounded<RunEntry>(new BoundedChannelOptions(capacity)
        {
            FullMode = BoundedChannelFullMode.Wait, // TryWrite then says false instead of dropping silently
            SingleReader = true,
            SingleWriter = false, // ticks come from the loop thread, stops from the queue's
            AllowSynchronousContinuations = false, // a tick never runs the writer's continuation
        });
        _thread = new Thread(Pump) { IsBackground = true, Name = "run.jsonl writer", Priority = ThreadPriority.BelowNormal };
    }

    /// <summary>The file's path.</summary>
    public string Path { get; }

    /// <summary>How many entries the channel holds.</summary>
    public int Capacity { get; }

    /// <summary>Entries (ticks and stops) dropped because the writer had fallen behind by more than <see cref="Capacity"/>.</summary>
    public long Dropped => Interlocked.Read(ref _dropped);

    /// <summary>What went wrong writing the file (the first failure, after which nothing more was written), or null.</summary>
    public string? Problem => _failure is { } f ? $"{Path} could not be written: {f.GetType().Name}: {f.Message}" : null;

    /// <summary>Tick records written so far.</summary>
    public long TicksWritten => Interlocked.Read(ref _ticksWritten);

    /// <summary>
    /// Creates (replaces) the file, writes the header record and flushes it, and starts the writer thread.
    /// </summary>
    /// <param name="path">The file.</param>
    /// <param name="header">What the header says.</param>
    /// <param name="plan">The mission's planned path, for <c>xtrack</c>.</param>
    /// <param name="waitWhenFull">Whether a full channel makes the poster wait rather than drop (virtual time).</param>
    /// <param name="capacity">How many entries the channel holds.</param>
    /// <returns>The open log.</returns>
    /// <exception cref="IOException">The file cannot be created or written.</exception>
    /// <exception cref="UnauthorizedAccessException">The file may not be created.</exception>
    public static RunLog Open(string path, RunLogHeader header, PlannedPath plan, bool waitWhenFull, int capacity = DefaultCapacity)
    {
        ArgumentNullException.ThrowIfNull(header);
        ArgumentOutOfRangeException.ThrowIfLessThan(capacity, 1);

        // FileShare.Read: the file may be read (tail -f, a dashboard, a test) while it is written.
        var file = new FileStream(path, FileMode.Create, FileAccess.Write, FileShare.Read, 1 << 16);
        RunLog log;
        try
        {
            log = new RunLog(path, file, plan, waitWhenFull, capacity);
            log.WriteHeader(header);
            log.FlushFile();
        }
        catch
        {
            file.Dispose();
            throw;
        }

        log._thread.Start();
        return log;
    }

    /// <summary>The version of Clumsy that writes the file: the informational version of the simulator's assembly.</summary>
    public static string ClumsyVersion { get; } =
        typeof(RunLog).Assembly.GetCustomAttribute<AssemblyInformationalVersionAttribute>()?.InformationalVersion
        ?? typeof(RunLog).Assembly.GetName().Version?.ToString()
        ?? "unknown";

    /// <summary>Queues a tick record; called on the loop thread. Never waits in real time (a full channel drops and counts).</summary>
    /// <param name="sample">The tick.</param>
    public void Post(in TickSample sample) => Post(new RunEntry(sample, default, IsStop: false));

    /// <summary>Queues a stop record.</summary>
    /// <param name="stop">The stop.</param>
    public void Post(in StopMarker stop) => Post(new RunEntry(default, stop, IsStop: true));

    /// <summary>
    /// Ends the stream of ticks and stops: completes the channel and waits until the writer thread has
    /// written everything in it and flushed. Posts after this are dropped and counted.
    /// </summary>
    public void Drain()
    {
        if (_drained)
        {
            return;
        }

        _drained = true;
        _channel.Writer.TryComplete();
        _thread.Join();
    }

    /// <summary>
    /// Writes the end record (after <see cref="Drain"/>, which it calls), flushes the file to disk and closes it.
    /// </summary>
    /// <param name="end">What the end record says.</param>
    /// <returns>Whether the whole file was written (else <see cref="Problem"/> says what went wrong).</returns>
    public bool WriteEnd(RunLogEnd end)
    {
        ArgumentNullException.ThrowIfNull(end);
        Drain();
        if (_failure is null)
        {
            try
            {
                WriteEndRecord(end);
                _file.Flush(flushToDisk: true);
            }
#pragma warning disable CA1031 // Whatever failed is reported as a problem of this file; the pictures and the summary still come.
            catch (Exception ex)
#pragma warning restore CA1031
            {
                _failure = ex;
            }
        }

        Close();
        return _failure is null;
    }

    /// <summary>Stops the writer thread and closes the file, without an end record if <see cref="WriteEnd"/> was not called.</summary>
    public void Dispose()
    {
        Drain();
        Close();
    }

    private void Post(RunEntry entry)
    {
        if (_channel.Writer.TryWrite(entry))
        {
            return;
        }

        if (_waitWhenFull)
        {
            WaitAndPost(entry);
            return;
        }

        Interlocked.Increment(ref _dropped);
    }

    /// <summary>Virtual time: waits for room (time stands still meanwhile) instead of dropping.</summary>
    private void WaitAndPost(RunEntry entry)
    {
        ChannelWriter<RunEntry> writer = _channel.Writer;
        while (!writer.TryWrite(entry))
        {
            if (!writer.WaitToWriteAsync().AsTask().GetAwaiter().GetResult())
            {
                Interlocked.Increment(ref _dropped); // completed: the run has ended
                return;
            }
        }
    }

    /// <summary>The writer thread: takes the entries out as they come and writes them; flushes at least every <see cref="FlushInterval"/>.</summary>
    private void Pump()
    {
        ChannelReader<RunEntry> reader = _channel.Reader;
        long lastFlush = Stopwatch.GetTimestamp();
        bool dirty = false;
        Task<bool>? waiting = null;
        while (true)
        {
            while (reader.TryRead(out RunEntry entry))
            {
                Write(entry);
                dirty = true;
                if (Stopwatch.GetElapsedTime(lastFlush) >= FlushInterval)
                {
                    FlushFile();
                    dirty = false;
                    lastFlush = Stopwatch.GetTimestamp();
                }
            }

            // Waits for more, or flushes what it has when nothing comes for a while (between rows, at the end).
            waiting ??= reader.WaitToReadAsync().AsTask();
            if (!waiting.Wait(FlushInterval))
            {
                if (dirty)
                {
                    FlushFile();
                    dirty = false;
                    lastFlush = Stopwatch.GetTimestamp();
                }

                continue;
            }

            bool more = waiting.GetAwaiter().GetResult();
            waiting = null;
            if (!more)
            {
                break; // completed and empty
            }
        }

        FlushFile();
    }

    private void Write(in RunEntry entry)
    {
        if (_failure is not null)
        {
            return; // the file is lost; the entries are still taken out so that no poster waits for room
        }

        try
        {
            if (entry.IsStop)
            {
                WriteStop(entry.Stop);
                _stopsWritten++;
            }
            else
            {
                WriteTick(entry.Tick);
                Interlocked.Increment(ref _ticksWritten);
            }
        }
#pragma warning disable CA1031 // The writer thread must not die: a dead writer would lose every later record and, in virtual time, leave the ticks waiting for room.
        catch (Exception ex)
#pragma warning restore CA1031
        {
            _failure ??= ex;
        }
    }

    private void WriteTick(in TickSample s)
    {
        Utf8JsonWriter w = _json;
        double xtrack = _plan.CrossTrack(s.Row, s.Action, s.State.X, s.State.Y);
        w.WriteStartObject();
        w.WriteString("record", "tick");
        w.WriteNumber("timeMs", Math.Round(s.TimeNs / 1e6, 6));
        w.WriteNumber("row", s.Row);
        w.WriteNumber("action", s.Action);
        w.WriteString("phase", s.Phase);
        w.WriteNumber("x", Math.Round(s.State.X, 3));
        w.WriteNumber("y", Math.Round(s.State.Y, 3));
        w.WriteNumber("heading", Math.Round(s.State.Heading, 6));
        w.WriteNumber("readX", Math.Round(s.Read.X, 3));
        w.WriteNumber("readY", Math.Round(s.Read.Y, 3));
        w.WriteNumber("readHeading", Math.Round(s.Read.Heading, 6));
        w.WriteNumber("cmdSpeed", Math.Round(s.State.CommandedSpeed, 3));
        w.WriteNumber("cmdAngle", Math.Round(s.State.CommandedAngle, 6));
        w.WriteNumber("speed", Math.Round(s.State.Speed, 3));
        w.WriteNumber("steering", Math.Round(s.State.SteeringAngle, 6));
        w.WriteNumber("latenessUs", Math.Round(s.LatenessNs / 1e3, 3));
        w.WriteNumber("xtrack", Math.Round(xtrack, 3));
        w.WriteEndObject();
        EndLine();
    }

    private void WriteStop(in StopMarker m)
    {
        Utf8JsonWriter w = _json;
        w.WriteStartObject();
        w.WriteString("record", "stop");
        w.WriteNumber("timeMs", Math.Round(m.TimeNs / 1e6, 6));
        w.WriteNumber("row", m.Row);
        w.WriteNumber("action", m.Action);
        w.WriteString("kind", m.Kind switch
        {
            StopKind.Condition => "condition",
            StopKind.Stopped => "stopped",
            _ => "faulted",
        });
        w.WriteString("label", m.Label);
        w.WriteNumber("x", Math.Round(m.X, 3));
        w.WriteNumber("y", Math.Round(m.Y, 3));
        w.WriteNumber("heading", Math.Round(m.Heading, 6));
        w.WriteEndObject();
        EndLine();
    }

    private void WriteHeader(RunLogHeader h)
    {
        Utf8JsonWriter w = _json;
        w.WriteStartObject();
        w.WriteString("record", "header");
        w.WriteNumber("format", FormatVersion);
        w.WriteString("clumsyVersion", ClumsyVersion);
        w.WriteString("mission", h.Mission);
        w.WriteString("missionFile", h.MissionFile);
        w.WriteNumber("seed", h.Seed);
        w.WriteString("clock", h.VirtualTime ? "virtual" : "real");
        w.WriteString("startUtc", h.StartUtc.UtcDateTime.ToString("yyyy-MM-dd'T'HH:mm:ss.fffffff'Z'", CultureInfo.InvariantCulture));
        w.WriteNumber("timeLimitMs", h.TimeLimitMs);
        w.WriteNumber("rows", h.Rows);
        w.WriteNumber("channelCapacity", Capacity);
        w.WriteStartObject("units");
        foreach ((string name, string unit, _) in Fields)
        {
            w.WriteString(name, unit);
        }

        w.WriteEndObject();
        w.WriteStartObject("fields");
        foreach ((string name, _, string meaning) in Fields)
        {
            w.WriteString(name, meaning);
        }

        w.WriteEndObject();
        w.WriteEndObject();
        EndLine();
    }

    private void WriteEndRecord(RunLogEnd e)
    {
        Utf8JsonWriter w = _json;
        w.WriteStartObject();
        w.WriteString("record", "end");
        w.WriteNumber("timeMs", Math.Round(e.MissionTime.Ticks / 1e4, 6));
        w.WriteNumber("exitCode", e.ExitCode);
        w.WriteString("result", e.Result);
        w.WriteBoolean("interrupted", e.Signal is not null);
        if (e.Signal is { } signal)
        {
            w.WriteString("signal", signal);
        }
        else
        {
            w.WriteNull("signal");
        }

        w.WriteBoolean("timedOut", e.TimedOut);
        if (e.StopReason is { } reason)
        {
            w.WriteString("stopReason", reason);
        }
        else
        {
            w.WriteNull("stopReason");
        }

        w.WriteNumber("ticks", e.TicksRecorded);
        w.WriteNumber("ticksWritten", TicksWritten);
        w.WriteNumber("stops", _stopsWritten);
        w.WriteNumber("dropped", Dropped);

        // The vehicle as it was when the files began to be written: stopped, drives zeroed.
        SimulatedVehicleState v = e.Vehicle;
        w.WriteBoolean("drivesZeroed", v.CommandedSpeed == 0);
        w.WriteNumber("zeroings", e.Zeroings);
        w.WriteNumber("cmdSpeed", Math.Round(v.CommandedSpeed, 3));
        w.WriteNumber("cmdAngle", Math.Round(v.CommandedAngle, 6));
        w.WriteNumber("speed", Math.Round(v.Speed, 3));
        w.WriteStartObject("endPose");
        w.WriteNumber("x", Math.Round(v.X, 3));
        w.WriteNumber("y", Math.Round(v.Y, 3));
        w.WriteNumber("heading", Math.Round(v.Heading, 6));
        w.WriteEndObject();
        w.WriteStartArray("rows");
        foreach (RowResult r in e.Rows)
        {
            w.WriteStartObject();
            w.WriteNumber("row", r.Index);
            w.WriteString("name", r.Name);
            w.WriteString("state", r.State.ToString());
            w.WriteNumber("durationMs", Math.Round(r.Duration.Ticks / 1e4, 3));
            if (r.StoppedReason is int stopped)
            {
                w.WriteNumber("stoppedReason", stopped);
            }
            else
            {
                w.WriteNull("stoppedReason");
            }

            if (r.Exception is { } ex)
            {
                w.WriteString("exception", ex.GetType().Name);
                w.WriteString("message", ex.Message);
            }
            else
            {
                w.WriteNull("exception");
            }

            w.WriteStartArray("actions");
            foreach (QueueItemState a in r.ActionStates)
            {
                w.WriteStringValue(a.ToString());
            }

            w.WriteEndArray();
            w.WriteEndObject();
        }

        w.WriteEndArray();
        w.WriteStartArray("problems");
        foreach (string p in e.Problems)
        {
            w.WriteStringValue(p);
        }

        w.WriteEndArray();
        w.WriteEndObject();
        EndLine();
    }

    /// <summary>Ends the record's line.</summary>
    private void EndLine()
    {
        _json.Flush();
        _file.WriteByte((byte)'\n');
        _json.Reset();
    }

    private void FlushFile()
    {
        if (_failure is not null)
        {
            return;
        }

        try
        {
            _file.Flush();
        }
        catch (Exception ex) when (ex is IOException or UnauthorizedAccessException or ObjectDisposedException)
        {
            _failure ??= ex; // a full disk must not end the run: the run goes on, the summary says what was lost
        }
    }

    private void Close()
    {
        if (_closed)
        {
            return;
        }

        _closed = true;
        try
        {
            _json.Dispose();
            _file.Dispose();
        }
        catch (IOException ex)
        {
            _failure ??= ex; // the last buffered bytes could not be written
        }
    }

    /// <summary>One entry of the channel: a tick or a stop.</summary>
    private readonly record struct RunEntry(TickSample Tick, StopMarker Stop, bool IsStop);
}
