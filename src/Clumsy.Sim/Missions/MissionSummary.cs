using System.Globalization;
using ClumsyCore;

namespace Clumsy.Sim.Missions;

/// <summary>Prints the summary of a mission run: a table of the rows, the tick statistics, where the vehicle ended, the files written.</summary>
internal static class MissionSummary
{
    /// <summary>The widest row name printed in the table.</summary>
    private const int NameWidth = 26;

    /// <summary>Prints the summary.</summary>
    /// <param name="w">Where.</param>
    /// <param name="mission">The mission.</param>
    /// <param name="options">How it ran.</param>
    /// <param name="result">The outcome.</param>
    /// <param name="facts">The rest of what is reported.</param>
    public static void Write(TextWriter w, Mission mission, MissionRunOptions options, MissionResult result, SummaryFacts facts)
    {
        CultureInfo inv = CultureInfo.InvariantCulture;
        int done = result.Rows.Count(r => r.State == QueueItemState.Done);
        string time = options.VirtualTime ? "virtual time" : "real time";
        w.WriteLine();
        w.WriteLine(string.Create(inv, $"Summary of '{mission.Name}' ({time}, seed {mission.Vehicle.Seed}): {done} of {result.Rows.Count} rows Done; mission time {result.MissionTime.TotalSeconds:0.00} s, wall time {facts.Wall.TotalSeconds:0.00} s"));
        if (facts.StopReason is { } stop)
        {
            w.WriteLine("  The queue was stopped: " + stop + ".");
        }

        if (facts.Signal is not null)
        {
            // The order of a stopped run: the vehicle first, the files after.
            SimulatedVehicleState v = facts.Final;
            string zeroed = v.CommandedSpeed == 0 ? "drives zeroed" : "DRIVES NOT ZEROED";
            w.WriteLine(string.Create(inv, $"  Stopped first: queue stopped, {zeroed} (commanded speed {v.CommandedSpeed:0.###} mm/s, angle {v.CommandedAngle:0.####} rad) before the files were written."));
        }

        w.WriteLine();
        w.WriteLine(string.Create(inv, $"  {"row",3}  {Pad("name", NameWidth)}  {"state",-7}  {"duration",9}  {"stopped_reason",14}  exception"));
        foreach (RowResult r in result.Rows)
        {
            string reason = r.StoppedReason is int sr ? sr.ToString(inv) : "-";
            string exception = r.Exception is null ? string.Empty : Describe(r.Exception);
            w.WriteLine(string.Create(inv, $"  {r.Index,3}  {Pad(r.Name, NameWidth)}  {r.State,-7}  {r.Duration.TotalSeconds,7:0.00} s  {reason,14}  {exception}").TrimEnd());
            if (r.Exception is not null)
            {
                w.WriteLine("         message: " + r.Exception.Message);
            }

            if (r.State != QueueItemState.Done)
            {
                w.WriteLine("         actions: " + string.Join(", ", r.ActionStates.Select((s, i) => string.Create(inv, $"{i} {s}"))));
            }

            foreach (string note in r.Notes)
            {
                w.WriteLine("         " + note);
            }
        }

        TickSummary t = result.Ticks;
        TimeSpan interval = result.Tasks.Count > 0 ? result.Tasks[0].Statistics.Interval : TimeSpan.Zero;
        GrantedPriority priority = result.Tasks.Count > 0 ? result.Tasks[0].Statistics.Priority : GrantedPriority.Normal;
        w.WriteLine();
        w.WriteLine(string.Create(inv, $"Tick statistics ({interval.TotalMilliseconds:0.###} ms interval, loop priority {priority}):"));
        w.WriteLine(string.Create(inv, $"  all {t.Tasks} DriveTasks: {t.Ticks} ticks, {t.Overruns} overruns ({t.MissedSlots} slots missed); lateness p50 {Us(t.LatenessP50Ns)}, p99 {Us(t.LatenessP99Ns)}, max {Us(t.LatenessMaxNs)}; longest MoveNext {Us(t.MoveNextMaxNs)}"));
        w.WriteLine(string.Create(inv, $"  {Pad("DriveTask", 34)}  {"ticks",6}  {"overruns",8}  {"p50",10}  {"p99",10}  {"max",10}"));
        foreach (TaskTicks task in result.Tasks)
        {
            DriveTaskStatistics s = task.Statistics;
            w.WriteLine(string.Create(inv, $"  {Pad(task.Name, 34)}  {s.Ticks,6}  {s.Overruns,8}  {Us(s.Lateness.P50Ns),10}  {Us(s.Lateness.P99Ns),10}  {Us(s.Lateness.MaxNs),10}"));
        }

        Pose end = result.EndPose;
        double fromStart = Math.Sqrt(Math.Pow(end.X - mission.Vehicle.StartX, 2) + Math.Pow(end.Y - mission.Vehicle.StartY, 2));
        string clearance = double.IsPositiveInfinity(facts.MinClearance) ? "no obstacle in the world" : string.Create(inv, $"closest approach to an obstacle {facts.MinClearance:0} mm");
        w.WriteLine();
        w.WriteLine(string.Create(inv, $"End: true pose ({end.X:0.0}, {end.Y:0.0}) mm, heading {end.Heading * 180 / Math.PI:0.0}°, {fromStart:0} mm from the start; odometer {facts.Odometer / 1000:0.00} m; {(facts.Collided ? "COLLIDED with an obstacle" : "no collision")}, {clearance}"));
        if (facts.MaxCrossTrackAt is { } at)
        {
            w.WriteLine(string.Create(inv, $"Path: largest distance from the planned path {facts.MaxCrossTrack:0.0} mm (row {at.Row}, action {at.Action}, at {at.TimeNs / 1e9:0.00} s; xtrack in run.jsonl)"));
        }

        w.WriteLine(string.Create(inv, $"Files: {string.Join(", ", result.OutputFiles)} ({facts.TickSamples} ticks recorded, {facts.TicksWritten} streamed to run.jsonl, {facts.Dropped} dropped)"));
        foreach (string problem in facts.Problems)
        {
            w.WriteLine("  Not written: " + problem);
        }

        string verdict = Verdict(result.ExitCode, result.Rows.Count, done, facts.Problems.Count > 0, facts.Signal);
        w.WriteLine(string.Create(inv, $"Result: {verdict}; exit code {result.ExitCode}"));
        w.Flush();
    }

    /// <summary>The run's outcome in words, as the summary's last line and run.jsonl's end record say it.</summary>
    /// <param name="exitCode">The exit code.</param>
    /// <param name="rows">How many rows.</param>
    /// <param name="done">How many of them are Done.</param>
    /// <param name="problems">Whether an output file could not be written.</param>
    /// <param name="signal">The signal that interrupted the run, or null.</param>
    /// <returns>The words.</returns>
    internal static string Verdict(int exitCode, int rows, int done, bool problems, string? signal) => exitCode switch
    {
        0 => "every row Done",
        _ when signal is not null => $"interrupted ({signal})",
        _ when problems && done == rows => "an output file could not be written",
        _ => string.Create(CultureInfo.InvariantCulture, $"{rows - done} row(s) not Done"),
    };

    /// <summary>An exception in one table cell: its type, and who stopped the task for a DriveStoppedException.</summary>
    private static string Describe(Exception ex) => ex is DriveStoppedException stopped
        ? $"{nameof(DriveStoppedException)} ({stopped.Reason})"
        : ex.GetType().Name;

    /// <summary>A duration in µs below a millisecond, in ms from there on.</summary>
    internal static string Us(long ns) => ns < 1_000_000
        ? string.Create(CultureInfo.InvariantCulture, $"{ns / 1e3:0.0} µs")
        : string.Create(CultureInfo.InvariantCulture, $"{ns / 1e6:0.00} ms");

    private static string Pad(string s, int width) => s.Length > width ? string.Concat(s.AsSpan(0, width - 1), "…") : s.PadRight(width);
}
