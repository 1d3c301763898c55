namespace ClumsyCore;

/// <summary>A change in the queue: a row or an action started or ended.</summary>
/// <param name="Row">The row.</param>
/// <param name="ActionIndex">The action concerned, or -1 for the row itself.</param>
/// <param name="State">The new state.</param>
/// <param name="Timestamp">When, on the queue's clock.</param>
public sealed record QueueEvent(QueueRowInfo Row, int ActionIndex, QueueItemState State, long Timestamp);
