namespace Clumsy.Vda5050;

/// <summary>What became of a received order.</summary>
/// <remarks><b>Threads.</b> A value; any thread.</remarks>
public enum OrderOutcome
{
    /// <summary>Taken over as a new order.</summary>
    Accepted,

    /// <summary>Taken over as an update of the current order.</summary>
    Updated,

    /// <summary>The same orderId and orderUpdateId again: discarded silently (§6.6.4.3).</summary>
    Ignored,

    /// <summary>Refused; <see cref="OrderDecision.Errors"/> says why. The order held before is unchanged.</summary>
    Rejected,
}
