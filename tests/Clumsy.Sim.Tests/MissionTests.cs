using System.Text.Json;
using Clumsy.Sim.Missions;
using ClumsyCore;
using Xunit.Abstractions;
using static Clumsy.Sim.Tests.MissionTestSupport;

namespace Clumsy.Sim.Tests;

/// <summary>The mission runner on the default mission and the example missions, in virtual time.</summary>
public sealed class MissionTests(ITestOutputHelper output)
{
    [Fact]
    public void DefaultMission_VirtualTime_EveryRowDone_ExitsZero()
    {
        using var temp = new TempFolder();
        (MissionResult result, string text, string folder) = RunVirtual(null, temp);
        output.WriteLine(text);

        Assert.Equal(0, result.ExitCode);
        Assert.Equal(4, result.Rows.Count);
        Assert.All(result.Rows, r => Assert.Equal(QueueItemState.Done, r.State));
        Assert.All(result.Rows, r => Assert.Null(r.Exception));
        Assert.Contains("4 of 4 rows Done", text, StringComparison.Ordinal);
        Assert.Contains("Result: every row Done; exit code 0", text, StringComparison.Ordinal);
        foreach (RowResult r in result.Rows)
        {
            Assert.Matches($@"\n\s+{r.Index}\s+{r.Name}\s+Done\s", text);
        }

        // The scenario happened: the pallet stopped the vehicle on the south aisle, it waited and resumed.
        Assert.Contains(result.Rows[0].Notes, n => n.Contains("obstacle stop #1", StringComparison.Ordinal) && n.EndsWith("resumed", StringComparison.Ordinal));
        Assert.Contains(result.Tasks, t => t.Name.StartsWith("row0.1.waitClear", StringComparison.Ordinal));
        Assert.Contains(result.Tasks, t => t.Name.StartsWith("row0.1.line (resumed", StringComparison.Ordinal));
        Assert.Contains("obstacle 'pallet' appears", text, StringComparison.Ordinal);
        Assert.Contains("obstacle 'pallet' is taken away", text, StringComparison.Ordinal);
        Assert.Contains("no collision", text, StringComparison.Ordinal);
        Assert.True(result.MissionTime < TimeSpan.FromMinutes(2), $"mission time {result.MissionTime}");

        // The loop closes near the start.
        double fromStart = Math.Sqrt((result.EndPose.X * result.EndPose.X) + (result.EndPose.Y * result.EndPose.Y));
        Assert.True(fromStart < 50, $"ended {fromStart:0} mm from the start");

        // Tick statistics: every tick counted, none late on the virtual clock.
        Assert.Equal(result.Tasks.Sum(t => t.Statistics.Ticks), result.Ticks.Ticks);
        Assert.Equal(0, result.Ticks.Overruns);
        Assert.Equal(0, result.Ticks.LatenessMaxNs);

        AssertPng(Path.Combine(folder, "trajectory.png"));
        AssertPng(Path.Combine(folder, "timing.png"));
        AssertRunLog(Path.Combine(folder, "run.jsonl"), result, expectedEnd: (0, 0));
    }

    [Fact]
    public void DefaultMission_SameSeedTwice_IdenticalRunLog_OtherSeedDiffers()
    {
        using var temp = new TempFolder();
        (MissionResult a, _, string folderA) = RunVirtual(null, temp, seed: 5, folderName: "a");
        (MissionResult b, _, string folderB) = RunVirtual(null, temp, seed: 5, folderName: "b");
        (MissionResult c, _, string folderC) = RunVirtual(null, temp, seed: 6, folderName: "c");

        Assert.Equal(0, a.ExitCode);
        Assert.Equal(0, b.ExitCode);
        Assert.Equal(0, c.ExitCode);
        // Byte for byte after the header (whose start time is the wall clock's); the headers differ in that only.
        byte[] logA = AfterHeader(Path.Combine(folderA, "run.jsonl"));
        byte[] logB = AfterHeader(Path.Combine(folderB, "run.jsonl"));
        byte[] logC = AfterHeader(Path.Combine(folderC, "run.jsonl"));
        output.WriteLine($"run.jsonl: {logA.Length} bytes after the header; end {a.EndPose} / {b.EndPose} / {c.EndPose}");
        Assert.True(logA.AsSpan().SequenceEqual(logB), "the same seed gave a different run.jsonl");
        Assert.Equal(a.EndPose, b.EndPose);
        Assert.False(logA.AsSpan().SequenceEqual(logC), "another seed gave the same run.jsonl");
        Assert.Equal(HeaderWithoutStart(Path.Combine(folderA, "run.jsonl")), HeaderWithoutStart(Path.Combine(folderB, "run.jsonl")));
    }

    [Fact]
    public void DefaultMission_TruePoseStaysWithin20mmOfThePlannedLoop()
    {
        using var temp = new TempFolder();
        (MissionResult result, string text, string folder) = RunVirtual(null, temp);
        Assert.Equal(0, result.ExitCode);
        Assert.Contains("Path: largest distance from the planned path", text, StringComparison.Ordinal);

        // The loop as the mission plans it: aisles joined by 1.5 m arcs.
        var loop = new AgvPath(
            PathSegment.Line(0, 0, 6500, 0),
            PathSegment.Arc(6500, 1500, 1500, -Math.PI / 2, Math.PI / 2),
            PathSegment.Line(6500, 3000, 0, 3000),
            PathSegment.Arc(0, 1500, 1500, Math.PI / 2, 3 * Math.PI / 2));
        double worst = 0;
        int ticks = 0;
        foreach (string line in File.ReadLines(Path.Combine(folder, "run.jsonl")))
        {
            using var doc = System.Text.Json.JsonDocument.Parse(line);
            if (doc.RootElement.GetProperty("record").GetString() != "tick")
            {
                continue; // the header, stops, the end
            }

            JsonElement x = doc.RootElement.GetProperty("x");
            ticks++;
            double own = loop.CrossTrack(x.GetDouble(), doc.RootElement.GetProperty("y").GetDouble());
            double logged = doc.RootElement.GetProperty("xtrack").GetDouble();
            // The logged xtrack is measured against the running action's own piece of the plan: the same
            // as against the whole loop, but for a stop a little past a piece's end (counted there): the
            // vehicle stops where its localisation, a few mm off, puts the end.
            Assert.InRange(Math.Abs(logged - own), 0, 10);

            worst = Math.Max(worst, Math.Max(Math.Abs(own), Math.Abs(logged)));
        }

        output.WriteLine($"largest distance from the planned loop over {ticks} ticks: {worst:0.0} mm");
        Assert.True(ticks > 1000, "run.jsonl has too few ticks for the check to mean anything");
        Assert.True(worst <= 20, $"{worst:0.0} mm from the planned loop");
    }

    [Fact]
    public void CurvedAisles_PathActionsWithArcsAndANurbs_AllRowsDone_EndsAtTheCurvesEnd()
    {
        using var temp = new TempFolder();
        (MissionResult result, string text, string folder) = RunVirtual(MissionFile("curved-aisles.json"), temp);
        output.WriteLine(text);

        Assert.Equal(0, result.ExitCode);
        Assert.All(result.Rows, r => Assert.Equal(QueueItemState.Done, r.State));
        AssertPng(Path.Combine(folder, "trajectory.png"));
        AssertRunLog(Path.Combine(folder, "run.jsonl"), result, expectedEnd: (-6000, 2000));
    }

    [Fact]
    public void WatchdogStall_StalledRowFails_RestOfRowSkipped_QueueHalts_NextRowNotRun()
    {
        using var temp = new TempFolder();
        (MissionResult result, string text, string folder) = RunVirtual(MissionFile("watchdog-stall.json"), temp);
        output.WriteLine(text);

        Assert.NotEqual(0, result.ExitCode);
        Assert.Equal(1, result.ExitCode);
        RowResult stalled = result.Rows[0];
        Assert.Equal(QueueItemState.Failed, stalled.State);
        var stop = Assert.IsType<DriveStoppedException>(stalled.Exception);
        Assert.Equal(StopReason.Watchdog, stop.Reason);
        Assert.Equal(-1, stalled.StoppedReason);
        Assert.Equal([QueueItemState.Done, QueueItemState.Done, QueueItemState.Failed, QueueItemState.Skipped], stalled.ActionStates);

        // A safety stop halts the queue: the vehicle does not move on by itself (issue 14, defect 7).
        Assert.Equal(QueueItemState.Skipped, result.Rows[1].State);
        Assert.Contains("DriveStoppedException (Watchdog)", text, StringComparison.Ordinal);
        Assert.Contains("the queue halted after a safety stop (Watchdog)", text, StringComparison.Ordinal);
        Assert.InRange(result.EndPose.X, 2000, 3500); // stopped in the stall, never drove row 1 to 5 m
        Assert.Contains("exit code 1", text, StringComparison.Ordinal);

        // The stalled tick blocked for 2 s: one overrun, and the longest MoveNext shows it.
        TaskTicks stall = Assert.Single(result.Tasks, t => t.Name == "row0.2.stall");
        Assert.Equal(1, stall.Statistics.Overruns);
        Assert.True(result.Ticks.MoveNextMaxNs >= 2_000_000_000);

        // The output files are written for a failed mission too.
        AssertPng(Path.Combine(folder, "trajectory.png"));
        AssertPng(Path.Combine(folder, "timing.png"));
        AssertRunLog(Path.Combine(folder, "run.jsonl"), result, expectedEnd: (result.EndPose.X, result.EndPose.Y));
    }

    [Fact]
    public void ActionThrows_RowFails_RestOfRowSkipped_NextRowDone()
    {
        using var temp = new TempFolder();
        (MissionResult result, string text, string folder) = RunVirtual(MissionFile("action-throws.json"), temp);
        output.WriteLine(text);

        Assert.Equal(1, result.ExitCode);
        RowResult failed = result.Rows[0];
        Assert.Equal(QueueItemState.Failed, failed.State);
        var ex = Assert.IsType<InvalidOperationException>(failed.Exception);
        Assert.Equal("simulated fault: the safety scanner reports a checksum error", ex.Message);
        Assert.Equal(-1, failed.StoppedReason);
        Assert.Equal([QueueItemState.Done, QueueItemState.Done, QueueItemState.Failed, QueueItemState.Skipped], failed.ActionStates);
        Assert.Equal(QueueItemState.Done, result.Rows[1].State);
        Assert.Contains("simulated fault: the safety scanner reports a checksum error", text, StringComparison.Ordinal);
        AssertRunLog(Path.Combine(folder, "run.jsonl"), result, expectedEnd: (4000, 0));
    }

    [Fact]
    public void WarehouseLoopFile_IsTheEmbeddedDefaultMission()
    {
        byte[] file = File.ReadAllBytes(MissionFile("warehouse-loop.json"));

        Assert.Equal(file, MissionLoader.DefaultMissionBytes());
    }

    [Fact]
    public void WarehouseLoopFile_RunsLikeTheDefault()
    {
        using var temp = new TempFolder();
        (MissionResult fromFile, _, string a) = RunVirtual(MissionFile("warehouse-loop.json"), temp, folderName: "file");
        (MissionResult embedded, _, string b) = RunVirtual(null, temp, folderName: "embedded");

        Assert.Equal(0, fromFile.ExitCode);
        Assert.Equal(embedded.EndPose, fromFile.EndPose);
        Assert.Equal(AfterHeader(Path.Combine(b, "run.jsonl")), AfterHeader(Path.Combine(a, "run.jsonl")));
    }

    [Fact]
    public void Cancelled_QueueStopped_RowsNotRunSkipped_FilesStillWritten_Exits130()
    {
        using var temp = new TempFolder();
        using var cts = new CancellationTokenSource();
        var writer = new StringWriter();
        string folder = Path.Combine(temp.Path, "out");
        cts.Cancel(); // as if Ctrl-C came at once: the queue is stopped as soon as the run registers for it

        MissionResult result = MissionRunner.Run(
            new MissionRunOptions { VirtualTime = true, OutputDirectory = folder, Cancellation = cts.Token },
            writer);
        output.WriteLine(writer.ToString());

        Assert.Equal(130, result.ExitCode);
        Assert.True(result.Interrupted);
        Assert.DoesNotContain(result.Rows, r => r.State == QueueItemState.Done);
        Assert.Contains("interrupted (Ctrl-C)", writer.ToString(), StringComparison.Ordinal);
        Assert.True(File.Exists(Path.Combine(folder, "run.jsonl")));
        AssertPng(Path.Combine(folder, "trajectory.png"));
    }

    [Fact]
    public void TimeoutConditionWithFail_FailsTheAction_TimeoutException()
    {
        using var temp = new TempFolder();
        string mission = temp.Write("timeout.json", """
            {
              "name": "timeout",
              "rows": [
                { "name": "too slow", "actions": [
                  { "type": "line", "srcX": 0, "srcY": 0, "dstX": 5000, "dstY": 0, "basespeed": 200,
                    "until": [ { "type": "timeout", "ms": 2000, "fail": true } ] },
                  { "type": "wait", "duration": 100 } ] },
                { "name": "ends early", "actions": [
                  { "type": "wait", "duration": 10000, "until": [ { "type": "timeout", "ms": 1000 } ] } ] }
              ]
            }
            """);

        (MissionResult result, string text, _) = RunVirtual(mission, temp);
        output.WriteLine(text);

        Assert.Equal(1, result.ExitCode);
        Assert.IsType<TimeoutException>(result.Rows[0].Exception);
        Assert.Equal(1, result.Rows[0].StoppedReason);
        Assert.Equal([QueueItemState.Failed, QueueItemState.Skipped], result.Rows[0].ActionStates);
        Assert.Equal(QueueItemState.Done, result.Rows[1].State);
        Assert.Equal(1, result.Rows[1].StoppedReason);
        Assert.Contains(result.Rows[1].Notes, n => n.Contains("ended by until[0] (timeout after 1000 ms)", StringComparison.Ordinal));
        Assert.InRange(result.Rows[1].Duration.TotalMilliseconds, 1000, 1100);
    }

    [Fact]
    public void TimeLimitReached_QueueStopped_ExitsOne()
    {
        using var temp = new TempFolder();
        string mission = temp.Write("slow.json", """
            {
              "name": "slow",
              "timeLimit": 3000,
              "rows": [
                { "name": "long wait", "actions": [ { "type": "wait", "duration": 60000 } ] },
                { "name": "never", "actions": [ { "type": "wait", "duration": 10 } ] }
              ]
            }
            """);

        (MissionResult result, string text, _) = RunVirtual(mission, temp);
        output.WriteLine(text);

        Assert.Equal(1, result.ExitCode);
        Assert.True(result.Interrupted);
        Assert.Equal(QueueItemState.Failed, result.Rows[0].State);
        Assert.IsType<DriveStoppedException>(result.Rows[0].Exception);
        Assert.Equal(QueueItemState.Skipped, result.Rows[1].State);
        Assert.Contains("the mission's time limit of 3 s was reached", text, StringComparison.Ordinal);
        Assert.InRange(result.MissionTime.TotalSeconds, 3, 4);
    }

    /// <summary>The bytes of run.jsonl after its header line.</summary>
    private static byte[] AfterHeader(string path)
    {
        byte[] bytes = File.ReadAllBytes(path);
        int newline = Array.IndexOf(bytes, (byte)'\n');
        Assert.True(newline > 0, $"{path} has no header line");
        return bytes[(newline + 1)..];
    }

    /// <summary>The header line of run.jsonl without its start time (the wall clock's).</summary>
    private static string HeaderWithoutStart(string path)
    {
        var header = System.Text.Json.Nodes.JsonNode.Parse(File.ReadLines(path).First())!.AsObject();
        Assert.True(header.Remove("startUtc"));
        return header.ToJsonString();
    }

    /// <summary>
    /// run.jsonl: a header, every tick (none dropped) with the documented keys, an end record that agrees
    /// with the result; time never goes back and moves on within an action; the last pose where expected.
    /// </summary>
    private void AssertRunLog(string path, MissionResult result, (double X, double Y) expectedEnd)
    {
        RunLogFile log = ReadCompleteRunLog(path);
        List<JsonElement> records = log.Ticks;
        Assert.Equal(result.Ticks.Ticks, records.Count);
        string[] keys = TickKeys;
        Assert.Equal(2, log.Header.GetProperty("format").GetInt32());
        Assert.Equal(result.MissionName, log.Header.GetProperty("mission").GetString());
        Assert.Equal("virtual", log.Header.GetProperty("clock").GetString());
        Assert.Equal(result.ExitCode, log.End.GetProperty("exitCode").GetInt32());
        Assert.Equal(records.Count, log.End.GetProperty("ticks").GetInt64());
        Assert.Equal(records.Count, log.End.GetProperty("ticksWritten").GetInt64());
        Assert.Equal(0, log.End.GetProperty("dropped").GetInt64());
        Assert.Equal(log.Stops.Count, log.End.GetProperty("stops").GetInt32());
        Assert.True(log.End.GetProperty("drivesZeroed").GetBoolean());
        Assert.Equal(result.Rows.Select(r => r.State.ToString()), log.End.GetProperty("rows").EnumerateArray().Select(r => r.GetProperty("state").GetString()));

        double lastTime = double.NegativeInfinity;
        (int Row, int Action, string Phase) lastKey = (-1, -1, string.Empty);
        foreach (JsonElement r in records)
        {
            double t = r.GetProperty("timeMs").GetDouble();
            var key = (r.GetProperty("row").GetInt32(), r.GetProperty("action").GetInt32(), r.GetProperty("phase").GetString()!);
            Assert.True(t >= lastTime, $"time went back from {lastTime} to {t} ms");
            if (key == lastKey)
            {
                Assert.True(t > lastTime, $"two ticks of {key} at {t} ms");
            }

            foreach (string k in keys.Where(k => k is not "phase" and not "record"))
            {
                Assert.True(double.IsFinite(r.GetProperty(k).GetDouble()), $"{k} is not finite at {t} ms");
            }

            lastTime = t;
            lastKey = key;
        }

        JsonElement last = records[^1];
        double dx = last.GetProperty("x").GetDouble() - expectedEnd.X;
        double dy = last.GetProperty("y").GetDouble() - expectedEnd.Y;
        double error = Math.Sqrt((dx * dx) + (dy * dy));
        output.WriteLine($"run.jsonl: {records.Count} ticks, last at {lastTime / 1000:0.00} s, {error:0.0} mm from {expectedEnd}");
        Assert.True(error < 50, $"the last recorded pose is {error:0} mm from {expectedEnd}");
    }
}
