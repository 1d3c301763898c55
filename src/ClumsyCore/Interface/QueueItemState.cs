namespace ClumsyCore;

/// <summary>Where a queue row (or one of its actions) is in its life.</summary>
public enum QueueItemState
{
    /// <summary>Queued, not started.</summary>
    Waiting,

    /// <summary>Running now.</summary>
    Running,

    /// <summary>Ran to its end without an exception.</summary>
    Done,

    /// <summary>Threw; the exception is in <see cref="QueueRowInfo.exception"/>.</summary>
    Failed,

    /// <summary>Never ran: an earlier action of its row failed, or the queue was stopped.</summary>
    Skipped,
}
