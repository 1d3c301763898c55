using ClumsyCore;
using Microsoft.Extensions.Logging;

namespace Clumsy.Hosting;

/// <summary>The hosting layer's log messages.</summary>
internal static partial class HostingLog
{
    [LoggerMessage(EventId = 301, Level = LogLevel.Information, Message = "Vehicle '{Vehicle}' started on the {ClockKind} clock: watchdog timeout {TimeoutMs} ms; configuration in force: {Configuration}.")]
    public static partial void Started(ILogger logger, string vehicle, string clockKind, double timeoutMs, Configuration configuration);

    [LoggerMessage(EventId = 302, Level = LogLevel.Information, Message = "Vehicle '{Vehicle}': {Why}; every drive zeroed, the queue stopped ({Skipped} waiting row(s) skipped).")]
    public static partial void ZeroedForShutdown(ILogger logger, string vehicle, string why, int skipped);

    [LoggerMessage(EventId = 303, Level = LogLevel.Error, Message = "Vehicle '{Vehicle}': drives failed to zero while the host was stopping; the others were zeroed.")]
    public static partial void ZeroFailed(ILogger logger, string vehicle, Exception exception);

    [LoggerMessage(EventId = 304, Level = LogLevel.Warning, Message = "Vehicle '{Vehicle}': the queue's running action did not give up within {TimeoutMs} ms of the stop; the host goes on stopping (the drives are zeroed).")]
    public static partial void QueueDidNotStop(ILogger logger, string vehicle, double timeoutMs);

    [LoggerMessage(EventId = 305, Level = LogLevel.Information, Message = "Vehicle '{Vehicle}' stopped: {Zeroings} zeroing(s), {WatchdogStops} watchdog stop(s), {RefusedWrites} refused late write(s).")]
    public static partial void Stopped(ILogger logger, string vehicle, long zeroings, long watchdogStops, long refusedWrites);
}
