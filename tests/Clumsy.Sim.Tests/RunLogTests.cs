using System.Globalization;
using System.Reflection;
using System.Runtime.InteropServices;
using System.Text.Json;
using Clumsy.Sim.Missions;
using ClumsyCore;
using Xunit.Abstractions;
using static Clumsy.Sim.Tests.MissionTestSupport;

namespace Clumsy.Sim.Tests;

/// <summary>
/// run.jsonl streamed while the mission runs: lines on disk before the end, the header and end
/// records, the renamed fields, and a cancelled run that stops the vehicle before anything is written.
/// Virtual time throughout; the waits are bounded and nothing is timed.
/// </summary>
public sealed class RunLogTests(ITestOutputHelper output)
{
    /// <summary>Upper bound of every wait for something another thread does; generous, for a loaded machine.</summary>
    private static readonly TimeSpan s_bound = TimeSpan.FromSeconds(120);

    [Fact]
    public async Task VirtualTime_TheFileHasTheTicksOfTheFirstRowWhileTheSecondRowIsStillToRun()
    {
        using var temp = new TempFolder();
        string mission = temp.Write("two-waits.json", """
            {
              "name": "two waits",
              "rows": [
                { "name": "short", "actions": [ { "type": "wait", "duration": 2000 } ] },
                { "name": "long", "actions": [ { "type": "wait", "duration": 60000 } ] }
              ]
            }
            """);
        string folder = Path.Combine(temp.Path, "out");
        string log = Path.Combine(folder, "run.jsonl");

        // The queue's thread prints "row 1 'long' started" and is held there: on a virtual clock the
        // whole run stands still (a participant blocked outside the clock holds time), and it cannot end
        // (the last row's end comes through the same thread). Meanwhile the file is read from here.
        using var gate = new GateWriter(line => line.Contains("row 1 'long' started", StringComparison.Ordinal));
        Task<MissionResult> run = Task.Run(() => MissionRunner.Run(new MissionRunOptions { MissionPath = mission, VirtualTime = true, OutputDirectory = folder }, gate));
        List<JsonElement> seen;
        try
        {
            Assert.True(WaitAny(gate.Hit, run), "the second row never started");
            Assert.False(run.IsCompleted, "the run ended although its second row is held");

            // The writer thread flushes at least every 200 ms: the first row's ticks come without the run going on.
            seen = WaitForRecords(log, records => records.Any(r => Kind(r) == "tick" && r.GetProperty("row").GetInt32() == 0));
            Assert.False(run.IsCompleted);
        }
        finally
        {
            gate.Release.Set();
        }

        MissionResult result = await run.WaitAsync(s_bound);
        output.WriteLine(gate.ToString());
        output.WriteLine($"while the second row was held: {seen.Count} records, the last {seen[^1]}");

        Assert.Equal("header", Kind(seen[0]));
        Assert.DoesNotContain(seen, r => Kind(r) == "end");
        Assert.DoesNotContain(seen, r => Kind(r) == "tick" && r.GetProperty("row").GetInt32() == 1);
        Assert.Equal(0, result.ExitCode);
        RunLogFile complete = ReadCompleteRunLog(log);
        Assert.Contains(complete.Ticks, r => r.GetProperty("row").GetInt32() == 1);
        Assert.Equal(result.Ticks.Ticks, complete.Ticks.Count);

        // What was on disk early is the start of the complete file, unchanged.
        Assert.Equal(seen.Select(r => r.GetRawText()), ReadRunLog(log).Take(seen.Count).Select(r => r.GetRawText()));
    }

    [Fact]
    public void HeaderAndEnd_SayWhatRanAndHowItEnded_EveryTickLineParses_ReadFieldsNamedAndDocumented()
    {
        using var temp = new TempFolder();
        string mission = MissionFile("warehouse-loop.json");
        DateTimeOffset before = DateTimeOffset.UtcNow;
        (MissionResult result, string text, string folder) = RunVirtual(mission, temp, seed: 7);
        DateTimeOffset after = DateTimeOffset.UtcNow;
        output.WriteLine(text);
        string path = Path.Combine(folder, "run.jsonl");

        RunLogFile log = ReadCompleteRunLog(path);
        JsonElement h = log.Header;
        Assert.Equal(2, h.GetProperty("format").GetInt32());
        string version = typeof(MissionRunner).Assembly.GetCustomAttribute<AssemblyInformationalVersionAttribute>()!.InformationalVersion;
        Assert.Equal(version, h.GetProperty("clumsyVersion").GetString());
        Assert.StartsWith("0.", version, StringComparison.Ordinal);
        Assert.Equal("Warehouse aisle loop", h.GetProperty("mission").GetString());
        Assert.Equal(mission, h.GetProperty("missionFile").GetString());
        Assert.Equal(7, h.GetProperty("seed").GetInt32());
        Assert.Equal("virtual", h.GetProperty("clock").GetString());
        var start = DateTimeOffset.Parse(h.GetProperty("startUtc").GetString()!, CultureInfo.InvariantCulture, DateTimeStyles.AssumeUniversal);
        Assert.InRange(start, before.AddSeconds(-1), after.AddSeconds(1)); // the wall clock's, not the virtual one's
        Assert.EndsWith("Z", h.GetProperty("startUtc").GetString(), StringComparison.Ordinal);
        Assert.Equal(4, h.GetProperty("rows").GetInt32());

        // Every field of a tick record has its unit and its meaning in the header.
        JsonElement units = h.GetProperty("units");
        JsonElement fields = h.GetProperty("fields");
        foreach (string key in TickKeys)
        {
            Assert.True(units.TryGetProperty(key, out JsonElement unit) && unit.GetString()!.Length > 0, $"no unit for {key}");
            Assert.True(fields.TryGetProperty(key, out JsonElement meaning) && meaning.GetString()!.Length > 10, $"no meaning for {key}");
        }

        Assert.Equal("mm", units.GetProperty("readX").GetString());
        Assert.Equal("mm", units.GetProperty("readY").GetString());
        Assert.Equal("rad", units.GetProperty("readHeading").GetString());
        Assert.Equal("mm/s", units.GetProperty("cmdSpeed").GetString());
        Assert.Contains("last pose a movement read", fields.GetProperty("readX").GetString(), StringComparison.Ordinal);
        Assert.DoesNotContain("meas", File.ReadAllText(path), StringComparison.Ordinal);

        // The read pose is the noisy one a movement steered on: on a line or a path (which read the pose every
        // tick) near the true pose but not equal to it; other actions read none, and it stays where it was.
        List<JsonElement> following = [.. log.Ticks.Where(t => t.GetProperty("phase").GetString()!.StartsWith("line", StringComparison.Ordinal) || t.GetProperty("phase").GetString() == "path")];
        Assert.True(following.Count > 1000, $"{following.Count} ticks on lines and paths");
        Assert.Contains(following, t => t.GetProperty("readX").GetDouble() != t.GetProperty("x").GetDouble());
        Assert.All(following.Skip(1), t => Assert.InRange(Math.Abs(t.GetProperty("readX").GetDouble() - t.GetProperty("x").GetDouble()), 0, 100));

        // The pallet's stop is a stop record.
        JsonElement stop = Assert.Single(log.Stops);
        Assert.Equal("condition", stop.GetProperty("kind").GetString());
        Assert.Equal(0, stop.GetProperty("row").GetInt32());

        JsonElement end = log.End;
        Assert.Equal(0, result.ExitCode);
        Assert.Equal(0, end.GetProperty("exitCode").GetInt32());
        Assert.Equal("every row Done", end.GetProperty("result").GetString());
        Assert.False(end.GetProperty("interrupted").GetBoolean());
        Assert.Equal(JsonValueKind.Null, end.GetProperty("signal").ValueKind);
        Assert.False(end.GetProperty("timedOut").GetBoolean());
        Assert.Equal(result.Ticks.Ticks, end.GetProperty("ticks").GetInt64());
        Assert.Equal(log.Ticks.Count, end.GetProperty("ticksWritten").GetInt64());
        Assert.Equal(0, end.GetProperty("dropped").GetInt64());
        Assert.Equal(1, end.GetProperty("stops").GetInt32());
        Assert.Equal(result.MissionTime.TotalMilliseconds, end.GetProperty("timeMs").GetDouble(), 3);
        Assert.Equal(result.EndPose.X, end.GetProperty("endPose").GetProperty("x").GetDouble(), 1);
        Assert.Equal(result.EndPose.Y, end.GetProperty("endPose").GetProperty("y").GetDouble(), 1);
        Assert.Equal(result.Rows.Select(r => (r.Index, r.Name, r.State.ToString())), end.GetProperty("rows").EnumerateArray().Select(r => (r.GetProperty("row").GetInt32(), r.GetProperty("name").GetString()!, r.GetProperty("state").GetString()!)));
        Assert.Empty(end.GetProperty("problems").EnumerateArray());
        Assert.Contains($"{result.Ticks.Ticks} ticks recorded, {result.Ticks.Ticks} streamed to run.jsonl, 0 dropped", text, StringComparison.Ordinal);
    }

    [Fact]
    public async Task CancelledBySigtermWhileDriving_VehicleStoppedFirst_ThenEverythingWritten_Exits143()
    {
        using var temp = new TempFolder();
        string mission = temp.Write("long-line.json", """
            {
              "name": "long line",
              "timeLimit": 3600000,
              "rows": [
                { "name": "a kilometre", "actions": [ { "type": "line", "srcX": 0, "srcY": 0, "dstX": 1000000, "dstY": 0, "basespeed": 1000 } ] }
              ]
            }
            """);
        string folder = Path.Combine(temp.Path, "out");
        using var cts = new CancellationTokenSource();
        using var asked = new ManualResetEventSlim();

        // The first status line (5 s of mission time, mid-line at speed) holds the run still while SIGTERM "comes".
        using var gate = new GateWriter(line => line.Contains("lateness p99", StringComparison.Ordinal));
        var options = new MissionRunOptions
        {
            MissionPath = mission,
            VirtualTime = true,
            OutputDirectory = folder,
            Cancellation = cts.Token,
            CancellationSignal = () =>
            {
                asked.Set();
                return PosixSignal.SIGTERM;
            },
        };
        Task<MissionResult> run = Task.Run(() => MissionRunner.Run(options, gate));
        Task? cancel = null;
        try
        {
            Assert.True(WaitAny(gate.Hit, run), "no status line came");
            cancel = Task.Run(cts.Cancel); // the runner's registration stops the queue on that thread
            Assert.True(asked.Wait(s_bound), "the cancellation did not reach the runner");
        }
        finally
        {
            gate.Release.Set();
        }

        MissionResult result = await run.WaitAsync(s_bound);
        await cancel!.WaitAsync(s_bound);
        string text = gate.ToString();
        output.WriteLine(text);

        Assert.Equal(143, result.ExitCode);
        Assert.True(result.Interrupted);
        Assert.Equal(QueueItemState.Failed, result.Rows[0].State);
        Assert.Contains("The queue was stopped: interrupted (SIGTERM).", text, StringComparison.Ordinal);
        Assert.Contains("Stopped first: queue stopped, drives zeroed (commanded speed 0 mm/s", text, StringComparison.Ordinal);
        Assert.Contains("Result: interrupted (SIGTERM); exit code 143", text, StringComparison.Ordinal);

        RunLogFile log = ReadCompleteRunLog(Path.Combine(folder, "run.jsonl"));
        Assert.Contains(log.Ticks, t => t.GetProperty("cmdSpeed").GetDouble() > 500); // it was driving
        JsonElement end = log.End;
        Assert.Equal(143, end.GetProperty("exitCode").GetInt32());
        Assert.True(end.GetProperty("interrupted").GetBoolean());
        Assert.Equal("SIGTERM", end.GetProperty("signal").GetString());
        Assert.Equal("interrupted (SIGTERM)", end.GetProperty("stopReason").GetString());
        Assert.Equal("interrupted (SIGTERM)", end.GetProperty("result").GetString());

        // The drives were zeroed before the files were written: the end record is the vehicle as it was then.
        Assert.True(end.GetProperty("drivesZeroed").GetBoolean());
        Assert.Equal(0, end.GetProperty("cmdSpeed").GetDouble());
        Assert.True(end.GetProperty("zeroings").GetInt64() >= 1);
        Assert.Equal(log.Ticks.Count, end.GetProperty("ticks").GetInt64());
        Assert.Equal(0, end.GetProperty("dropped").GetInt64());
        Assert.Equal("Failed", end.GetProperty("rows")[0].GetProperty("state").GetString());
        Assert.Equal("DriveStoppedException", end.GetProperty("rows")[0].GetProperty("exception").GetString());
        AssertPng(Path.Combine(folder, "trajectory.png"));
        AssertPng(Path.Combine(folder, "timing.png"));
    }

    [Fact]
    public void RunJsonlCannotBeCreated_RefusedBeforeAnythingMoves()
    {
        using var temp = new TempFolder();
        string folder = Path.Combine(temp.Path, "out");
        Directory.CreateDirectory(Path.Combine(folder, "run.jsonl")); // a folder where the file should go
        var runner = new MissionRunner(new MissionRunOptions { VirtualTime = true, OutputDirectory = folder }, new StringWriter());

        IOException ex = Assert.ThrowsAny<IOException>(() => runner.Run());

        output.WriteLine(ex.Message);
        Assert.Contains("run.jsonl cannot be created", ex.Message, StringComparison.Ordinal);
        Assert.Equal(0, runner.DriveTasksStarted);
        Assert.False(File.Exists(Path.Combine(folder, "trajectory.png")));
    }

    [Fact]
    public void RunLog_PostedFromSeveralThreads_EveryRecordWrittenOrCountedAsDropped_EndRecordAgrees()
    {
        using var temp = new TempFolder();
        string path = Path.Combine(temp.Path, "run.jsonl");
        Mission mission = MissionLoader.LoadDefault();
        var header = new RunLogHeader(mission.Name, mission.Source, 1, VirtualTime: false, DateTimeOffset.UtcNow, mission.TimeLimitMs, mission.Rows.Count);
        const int Threads = 3;
        const int PerThread = 5000;

        // A small channel and three posters that never wait: the writer may fall behind; nothing is lost unnoticed.
        using RunLog log = RunLog.Open(path, header, new PlannedPath(mission), waitWhenFull: false, capacity: 64);
        var state = new SimulatedVehicleState(0, 100, 2, 0.01, 500, 0.1, 0, 500, 0.1);
        Parallel.For(0, Threads, new ParallelOptions { MaxDegreeOfParallelism = Threads }, t =>
        {
            for (int i = 0; i < PerThread; i++)
            {
                log.Post(new TickSample(((t * PerThread) + i) * 20_000_000L, 0, 1, "line", state, new Pose(101, 2, 0.01, 0), 0));
            }
        });
        log.Drain();
        output.WriteLine($"{log.TicksWritten} written, {log.Dropped} dropped");
        Assert.Equal(Threads * PerThread, log.TicksWritten + log.Dropped);
        Assert.True(log.WriteEnd(new RunLogEnd(TimeSpan.FromSeconds(1), 0, "every row Done", null, false, null, Threads * PerThread, state with { CommandedSpeed = 0 }, 0, [], [])));

        RunLogFile file = ReadCompleteRunLog(path);
        Assert.Equal(log.TicksWritten, file.Ticks.Count);
        Assert.Equal(log.Dropped, file.End.GetProperty("dropped").GetInt64());
        Assert.Equal(Threads * PerThread, file.End.GetProperty("ticks").GetInt64());
        // xtrack is computed by the writer from the plan: (100, 2) is 2 mm left of row 0's south aisle, the line (0, 0) → (6500, 0).
        Assert.All(file.Ticks, r => Assert.Equal(2, r.GetProperty("xtrack").GetDouble(), 6));
    }

    [Fact]
    public void RunLog_Post_AllocatesNothingPerTick()
    {
        using var temp = new TempFolder();
        Mission mission = MissionLoader.LoadDefault();
        var header = new RunLogHeader(mission.Name, mission.Source, 1, VirtualTime: false, DateTimeOffset.UtcNow, mission.TimeLimitMs, mission.Rows.Count);
        using RunLog log = RunLog.Open(Path.Combine(temp.Path, "run.jsonl"), header, new PlannedPath(mission), waitWhenFull: false);
        var sample = new TickSample(0, 0, 1, "line", new SimulatedVehicleState(0, 100, 2, 0.01, 500, 0.1, 0, 500, 0.1), new Pose(101, 2, 0.01, 0), 0);
        const int Posts = 20_000;

        // Warm up: the channel's ring grows to its working size, the code is compiled.
        for (int i = 0; i < Posts; i++)
        {
            log.Post(sample);
        }

        long before = GC.GetAllocatedBytesForCurrentThread();
        for (int i = 0; i < Posts; i++)
        {
            log.Post(sample);
        }

        long allocated = GC.GetAllocatedBytesForCurrentThread() - before;
        log.Drain();
        output.WriteLine($"{allocated} bytes allocated by {Posts} posts; {log.TicksWritten} written, {log.Dropped} dropped");

        // Less than a byte a post: no object per tick (the smallest is 24 bytes). What the writer thread allocates is its own.
        Assert.InRange(allocated, 0, Posts - 1);
        Assert.Equal(2 * Posts, log.TicksWritten + log.Dropped);
    }

    /// <summary>Waits (bounded) for the gate to be hit or the run to end; true if the gate was hit.</summary>
    private static bool WaitAny(ManualResetEventSlim hit, Task run)
    {
        int which = WaitHandle.WaitAny([hit.WaitHandle, ((IAsyncResult)run).AsyncWaitHandle], s_bound);
        return which == 0 || hit.IsSet;
    }

    /// <summary>Reads run.jsonl (still being written) until <paramref name="enough"/> holds for its complete lines, within the bound.</summary>
    private static List<JsonElement> WaitForRecords(string path, Func<List<JsonElement>, bool> enough)
    {
        DateTime until = DateTime.UtcNow + s_bound;
        while (true)
        {
            if (File.Exists(path))
            {
                List<JsonElement> records = ReadWholeLines(path);
                if (records.Count > 0 && enough(records))
                {
                    return records;
                }
            }

            Assert.True(DateTime.UtcNow < until, $"{path} did not get the expected records within {s_bound.TotalSeconds} s");
            Thread.Sleep(50);
        }
    }
}

/// <summary>
/// Output that holds the thread which writes the first line matching a predicate until
/// <see cref="Release"/> is set (at most two minutes, so that a failing test does not hang).
/// </summary>
internal sealed class GateWriter(Func<string, bool> match) : StringWriter(CultureInfo.InvariantCulture)
{
    private int _tripped;

    /// <summary>Set when the matching line came.</summary>
    public ManualResetEventSlim Hit { get; } = new();

    /// <summary>Set to let the held thread go on.</summary>
    public ManualResetEventSlim Release { get; } = new();

    public override void WriteLine(string? value)
    {
        if (value is not null && match(value) && Interlocked.Exchange(ref _tripped, 1) == 0)
        {
            Hit.Set();
            Release.Wait(TimeSpan.FromMinutes(2));
        }

        base.WriteLine(value);
    }

    protected override void Dispose(bool disposing)
    {
        if (disposing)
        {
            Release.Set();
            Hit.Dispose();
            Release.Dispose();
        }

        base.Dispose(disposing);
    }
}
