using System.Diagnostics;
using System.Diagnostics.Metrics;
using Microsoft.Extensions.Logging;

namespace ClumsyCore;

/// <summary>
/// The engine's instruments, on the meter <c>Clumsy.DriveTask</c> (watch with
/// <c>dotnet-counters monitor --counters Clumsy.DriveTask</c>), and its log messages.
/// </summary>
/// <remarks>
/// Names and units follow the OpenTelemetry conventions: lower-case dotted names, durations in
/// seconds (<c>s</c>), counts with an annotation unit (<c>{tick}</c>). Every measurement carries the
/// task's tags (<see cref="PilotTag"/>, <see cref="TaskTag"/>), made once per task by
/// <see cref="TagsFor"/>, so a fleet can be split per vehicle without a tick allocating.
/// </remarks>
internal static partial class DriveTaskTelemetry
{
    /// <summary>The meter's name.</summary>
    public const string MeterName = "Clumsy.DriveTask";

    /// <summary>The tag naming the pilot (vehicle) a task drives; absent for a task that drives no pilot.</summary>
    public const string PilotTag = "clumsy.pilot.name";

    /// <summary>The tag naming the task (<see cref="DriveTaskOptions.Name"/>; <see cref="UnnamedTask"/> when it has none).</summary>
    public const string TaskTag = "clumsy.drivetask.name";

    /// <summary>The tag on <see cref="Stops"/> saying why the task ended.</summary>
    public const string StopReasonTag = "clumsy.drivetask.stop_reason";

    /// <summary>
    /// The task tag of a task given no name: its own name (<c>DriveTask#N</c>) is new for every task
    /// and would make a new time series per run.
    /// </summary>
    public const string UnnamedTask = "unnamed";

    /// <summary>Bucket boundaries for tick lateness and duration, in seconds: 1 µs to 1 s (the OpenTelemetry defaults are for milliseconds).</summary>
    private static readonly double[] s_tickBuckets =
        [0, 1e-6, 5e-6, 1e-5, 2.5e-5, 5e-5, 1e-4, 2.5e-4, 5e-4, 1e-3, 2.5e-3, 5e-3, 1e-2, 2.5e-2, 5e-2, 0.1, 0.25, 0.5, 1];

    /// <summary>The meter.</summary>
    private static readonly Meter s_meter = new(MeterName, "2.0");

    /// <summary>Movement ticks run (a <c>MoveNext()</c> of the movement each).</summary>
    public static readonly Counter<long> Ticks = s_meter.CreateCounter<long>("clumsy.drivetask.ticks", "{tick}", "Movement ticks run");

    /// <summary>Overrunning ticks.</summary>
    public static readonly Counter<long> Overruns = s_meter.CreateCounter<long>("clumsy.drivetask.overruns", "{tick}", "Ticks that ended after the next deadline");

    /// <summary>Tick lateness, seconds.</summary>
    public static readonly Histogram<double> Lateness = s_meter.CreateHistogram(
        "clumsy.drivetask.tick.lateness", "s", "Tick start minus its deadline", tags: null, new InstrumentAdvice<double> { HistogramBucketBoundaries = s_tickBuckets });

    /// <summary>How long the movement's <c>MoveNext()</c> of a tick took, seconds.</summary>
    public static readonly Histogram<double> Duration = s_meter.CreateHistogram(
        "clumsy.drivetask.tick.duration", "s", "How long a tick's MoveNext() of the movement took", tags: null, new InstrumentAdvice<double> { HistogramBucketBoundaries = s_tickBuckets });

    /// <summary>Tasks ended, tagged with why.</summary>
    public static readonly Counter<long> Stops = s_meter.CreateCounter<long>("clumsy.drivetask.stops", "{stop}", "DriveTasks ended, by reason");

    /// <summary>Tasks running now.</summary>
    public static readonly UpDownCounter<long> Active = s_meter.CreateUpDownCounter<long>("clumsy.drivetask.active", "{task}", "DriveTasks running");

    /// <summary>The tags of every measurement of a task; made once, when the task is created.</summary>
    /// <param name="pilot">The pilot's name, or null when the task drives no pilot.</param>
    /// <param name="task">The name given in the options, or null.</param>
    /// <returns>The tags, in a fixed order.</returns>
    public static KeyValuePair<string, object?>[] TagsFor(string? pilot, string? task) => pilot is null
        ? [new(TaskTag, task ?? UnnamedTask)]
        : [new(PilotTag, pilot), new(TaskTag, task ?? UnnamedTask)];

    /// <summary>Counts a task in.</summary>
    public static void TaskStarted(KeyValuePair<string, object?>[] tags) => Active.Add(1, tags);

    /// <summary>Counts a task out, with why it ended.</summary>
    public static void TaskEnded(StopReason reason, KeyValuePair<string, object?>[] tags)
    {
        Active.Add(-1, tags);
        if (Stops.Enabled)
        {
            var withReason = new TagList(tags) { { StopReasonTag, ReasonTag(reason) } };
            Stops.Add(1, in withReason);
        }
    }

    private static string ReasonTag(StopReason reason) => reason switch
    {
        StopReason.Completed => "completed",
        StopReason.ConditionFired => "condition",
        StopReason.Faulted => "faulted",
        StopReason.StopRequested => "stop_requested",
        StopReason.DriveStop => "drive_stop",
        StopReason.Watchdog => "watchdog",
        _ => "none",
    };

    [LoggerMessage(EventId = 1, Level = LogLevel.Warning, Message = "DriveTask '{Task}' overran its {IntervalMs} ms slot: tick {Tick} ended {OverByUs} µs after the next deadline; {Overruns} overruns so far ({Suppressed} not logged since the last message).")]
    public static partial void Overrun(ILogger logger, string task, double intervalMs, long tick, double overByUs, long overruns, long suppressed);

    [LoggerMessage(EventId = 2, Level = LogLevel.Warning, Message = "DriveTask '{Task}': the movement ended on its very first MoveNext() without yielding; it probably lacks a 'yield return' per control cycle.")]
    public static partial void NeverYielded(ILogger logger, string task);

    [LoggerMessage(EventId = 3, Level = LogLevel.Information, Message = "DriveTask '{Task}' ended: {Reason} (stopped_reason {StoppedReason}) after {Ticks} ticks. {Detail}")]
    public static partial void Ended(ILogger logger, string task, StopReason reason, int stoppedReason, long ticks, string detail);

    [LoggerMessage(EventId = 4, Level = LogLevel.Error, Message = "DriveTask '{Task}': {What}")]
    public static partial void Failure(ILogger logger, string task, string what, Exception exception);

    [LoggerMessage(EventId = 6, Level = LogLevel.Information, Message = "DriveTask '{Task}' is {State} ({Reason}): condition {Id} was not started, since there is nothing left for it to stop.")]
    public static partial void ConditionAfterEnd(ILogger logger, string task, DriveTaskState state, StopReason reason, int id);

    [LoggerMessage(EventId = 5, Level = LogLevel.Debug, Message = "DriveTask '{Task}' loop thread priority: asked {Asked}, got {Granted}.")]
    public static partial void PriorityResult(ILogger logger, string task, DriveThreadPriority asked, GrantedPriority granted);
}
