using Microsoft.Extensions.Logging;

namespace ClumsyCore;

/// <summary>The pilot's log messages.</summary>
internal static partial class PilotLog
{
    [LoggerMessage(EventId = 101, Level = LogLevel.Warning, Message = "Pilot '{Pilot}': SecurityCheck watchdog stopped the vehicle: {Why}.")]
    public static partial void WatchdogFired(ILogger logger, string pilot, string why);

    [LoggerMessage(EventId = 102, Level = LogLevel.Critical, Message = "Pilot '{Pilot}': zeroing the drives failed.")]
    public static partial void ZeroFailed(ILogger logger, string pilot, Exception exception);

    [LoggerMessage(EventId = 103, Level = LogLevel.Error, Message = "Pilot '{Pilot}': the watchdog's check failed; it keeps watching.")]
    public static partial void WatchdogFailed(ILogger logger, string pilot, Exception exception);
}
