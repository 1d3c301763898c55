using System.Diagnostics.Metrics;
using Microsoft.Extensions.Logging;

namespace ClumsyCore;

/// <summary>
/// The engine's counters, on the meter <c>Clumsy.DriveTask</c> (watch with
/// <c>dotnet-counters monitor --counters Clumsy.DriveTask</c>), and its log messages.
/// </summary>
internal static partial class DriveTaskTelemetry
{
    /// <summary>The meter's name.</summary>
    public const string MeterName = "Clumsy.DriveTask";

    /// <summary>The meter.</summary>
    private static readonly Meter s_meter = new(MeterName, "1.0");

    /// <summary>Ticks run, over all DriveTasks.</summary>
    public static readonly Counter<long> Ticks = s_meter.CreateCounter<long>("clumsy.drivetask.ticks", "{tick}", "Movement ticks run");

    /// <summary>Overrunning ticks.</summary>
    public static readonly Counter<long> Overruns = s_meter.CreateCounter<long>("clumsy.drivetask.overruns", "{tick}", "Ticks that ended after the next deadline");

    /// <summary>Tick lateness.</summary>
    public static readonly Histogram<double> Lateness = s_meter.CreateHistogram<double>("clumsy.drivetask.lateness", "us", "Tick start minus its deadline");

    /// <summary>Stops, tagged by cause.</summary>
    public static readonly Counter<long> Stops = s_meter.CreateCounter<long>("clumsy.drivetask.stops", "{stop}", "DriveTasks ended, by cause");

    /// <summary>DriveTasks running now.</summary>
    private static long s_running;

    static DriveTaskTelemetry()
    {
        s_meter.CreateObservableGauge("clumsy.drivetask.running", () => Interlocked.Read(ref s_running), "{task}", "DriveTasks running");
    }

    /// <summary>Counts a task in.</summary>
    public static void TaskStarted() => Interlocked.Increment(ref s_running);

    /// <summary>Counts a task out.</summary>
    public static void TaskEnded(StopReason reason)
    {
        Interlocked.Decrement(ref s_running);
        if (Stops.Enabled)
        {
            Stops.Add(1, new KeyValuePair<string, object?>("cause", ReasonTag(reason)));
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

/// <summary>Asks the operating system for a better priority for the calling loop thread.</summary>
internal static class ThreadTuning
{
    /// <summary>Applies <paramref name="asked"/> to the calling thread; never throws.</summary>
    public static GrantedPriority Apply(DriveThreadPriority asked)
    {
        if (!LinuxNative.IsSupported)
        {
            try
            {
                Thread.CurrentThread.Priority = asked == DriveThreadPriority.Normal ? ThreadPriority.Normal : ThreadPriority.AboveNormal;
            }
            catch (ThreadStateException)
            {
                return GrantedPriority.Refused;
            }

            return asked == DriveThreadPriority.Normal ? GrantedPriority.Normal : GrantedPriority.Raised;
        }

        try
        {
            LinuxNative.TrySetMinimalTimerSlack();
            if (asked == DriveThreadPriority.RealTime && LinuxNative.TrySetThreadFifo(20))
            {
                return GrantedPriority.RealTime;
            }

            if (asked != DriveThreadPriority.Normal)
            {
                return LinuxNative.TrySetThreadNice(-10) ? GrantedPriority.Raised : GrantedPriority.Refused;
            }
        }
        catch (Exception ex) when (ex is DllNotFoundException or EntryPointNotFoundException)
        {
            return GrantedPriority.Refused;
        }

        return GrantedPriority.Normal;
    }
}
