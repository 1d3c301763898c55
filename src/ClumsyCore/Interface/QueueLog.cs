using Microsoft.Extensions.Logging;

namespace ClumsyCore;

/// <summary>The queue's log messages.</summary>
internal static partial class QueueLog
{
    [LoggerMessage(EventId = 201, Level = LogLevel.Error, Message = "Queue row {Row} '{RowName}': action {Action} '{ActionName}' failed; the rest of the row is skipped.")]
    public static partial void ActionFailed(ILogger logger, int row, string rowName, int action, string actionName, Exception exception);

    [LoggerMessage(EventId = 202, Level = LogLevel.Warning, Message = "Queue stopped ({Reason}); {Skipped} waiting row(s) skipped.")]
    public static partial void Stopped(ILogger logger, string reason, int skipped);

    [LoggerMessage(EventId = 203, Level = LogLevel.Error, Message = "A queue Changed handler threw; the queue goes on.")]
    public static partial void HandlerFailed(ILogger logger, Exception exception);

    [LoggerMessage(EventId = 204, Level = LogLevel.Warning, Message = "Queue row {Row} '{RowName}' failed by a safety stop ({Reason}): the queue is halted until Resume().")]
    public static partial void Halted(ILogger logger, int row, string rowName, StopReason reason);
}
