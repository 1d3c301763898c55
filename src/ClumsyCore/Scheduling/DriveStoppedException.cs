namespace ClumsyCore;

/// <summary>
/// Thrown by <see cref="DriveTask.Wait()"/> and <see cref="DriveTask.WaitDriveTask(IEnumerable{bool})"/>
/// when a DriveTask was stopped from outside the movement: its <c>stopToken</c>, the pilot's
/// <c>DriveStop()</c>, or the <c>SecurityCheck</c> watchdog. The drives were zeroed and every
/// iterator disposed before it is thrown.
/// </summary>
/// <remarks>It derives from <see cref="OperationCanceledException"/>, so code that treats cancellation generally catches it too.</remarks>
public sealed class DriveStoppedException : OperationCanceledException
{
    /// <summary>Creates the exception.</summary>
    public DriveStoppedException()
        : this("The DriveTask was stopped.")
    {
    }

    /// <summary>Creates the exception with a message.</summary>
    /// <param name="message">The message.</param>
    public DriveStoppedException(string message)
        : base(message)
    {
        Reason = StopReason.StopRequested;
        TaskName = string.Empty;
    }

    /// <summary>Creates the exception with a message and an inner exception.</summary>
    /// <param name="message">The message.</param>
    /// <param name="innerException">The inner exception.</param>
    public DriveStoppedException(string message, Exception? innerException)
        : base(message, innerException)
    {
        Reason = StopReason.StopRequested;
        TaskName = string.Empty;
    }

    /// <summary>Creates the exception for a stopped task.</summary>
    /// <param name="taskName">The DriveTask's name.</param>
    /// <param name="reason">Who stopped it.</param>
    /// <param name="detail">What happened, in words.</param>
    /// <param name="innerException">An exception the movement threw while it was being stopped, if any.</param>
    public DriveStoppedException(string taskName, StopReason reason, string detail, Exception? innerException = null)
        : this(taskName, reason, detail, innerException, null)
    {
    }

    /// <summary>Creates the exception for a stopped task whose drives could not all be zeroed.</summary>
    /// <param name="taskName">The DriveTask's name.</param>
    /// <param name="reason">Why it stopped.</param>
    /// <param name="detail">What happened, in words.</param>
    /// <param name="innerException">An exception the movement threw while it was being stopped, if any; else the zeroing failure.</param>
    /// <param name="zeroingFailure">The drives that failed to zero (throwing or hanging), or null when all were zeroed.</param>
    public DriveStoppedException(string taskName, StopReason reason, string detail, Exception? innerException, AggregateException? zeroingFailure)
        : base(Describe(taskName, reason, detail, zeroingFailure), innerException ?? zeroingFailure)
    {
        TaskName = taskName;
        Reason = reason;
        Detail = detail;
        ZeroingFailure = zeroingFailure;
    }

    /// <summary>Who stopped the task: <see cref="StopReason.StopRequested"/>, <see cref="StopReason.DriveStop"/> or <see cref="StopReason.Watchdog"/>.</summary>
    public StopReason Reason { get; }

    /// <summary>
    /// The drives that could not be zeroed when the task stopped (one inner exception each: the
    /// writer's own exception, or a <see cref="TimeoutException"/> for a writer that hung), or null
    /// when every drive was zeroed. The stop's <see cref="Reason"/> is kept either way.
    /// </summary>
    public AggregateException? ZeroingFailure { get; }

    /// <summary>The stopped DriveTask's name.</summary>
    public string TaskName { get; }

    /// <summary>What happened, in words (for the watchdog: how old the last completed cycle was).</summary>
    public string? Detail { get; }

    private static string Describe(string taskName, StopReason reason, string detail, AggregateException? zeroingFailure)
    {
        string who = reason switch
        {
            StopReason.Watchdog => "by the SecurityCheck watchdog",
            StopReason.DriveStop => "by DriveStop()",
            StopReason.ConditionFired => "by its stop condition",
            _ => "by a stop request (stopToken)",
        };
        string zeroed = zeroingFailure is null
            ? "the drives were zeroed"
            : $"ZEROING FAILED: {string.Join(" ", zeroingFailure.InnerExceptions.Select(e => e.Message))} The other drives were zeroed";
        return string.IsNullOrEmpty(detail)
            ? $"DriveTask '{taskName}' was stopped {who}; {zeroed}."
            : $"DriveTask '{taskName}' was stopped {who}: {detail}; {zeroed}.";
    }
}
