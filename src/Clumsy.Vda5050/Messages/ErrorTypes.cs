namespace Clumsy.Vda5050;

/// <summary>The error types Clumsy reports.</summary>
/// <remarks><b>Threads.</b> Constants; any thread.</remarks>
public static class ErrorTypes
{
    /// <summary>A malformed message (§6.6.4.1): not valid against the schema, or a broken structure.</summary>
    public const string ValidationError = "validationError";

    /// <summary>An order the vehicle cannot perform (§6.6.4.2), or a new order while one runs.</summary>
    public const string OrderError = "orderError";

    /// <summary>An order update the vehicle refuses (§6.6.4.3): stale, or not a continuation.</summary>
    public const string OrderUpdateError = "orderUpdateError";

    /// <summary>cancelOrder without an order (§6.6.3.2).</summary>
    public const string NoOrderToCancel = "noOrderToCancel";

    /// <summary>The vehicle was stopped by its safety chain (watchdog, DriveStop) or its movement failed during an order (FATAL).</summary>
    public const string SafetyStop = "safetyStop";

    /// <summary>The vehicle ended an edge but is not within the end node's deviation (FATAL).</summary>
    public const string NodeNotReached = "nodeNotReached";

    /// <summary>An obstacle in the protective field stopped the vehicle on an edge (WARNING while it lasts).</summary>
    public const string FieldViolation = "fieldViolation";

    /// <summary>A node action that failed (a drop without a load).</summary>
    public const string ActionFailed = "actionFailed";

    /// <summary>An instant action the vehicle does not know, or cannot perform now.</summary>
    public const string InstantActionError = "instantActionError";
}
