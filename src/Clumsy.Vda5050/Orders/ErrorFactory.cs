using System.Globalization;

namespace Clumsy.Vda5050;

/// <summary>Builds the errors Clumsy reports, each with the references a master matches them by.</summary>
/// <remarks><b>Threads.</b> Pure functions; any thread.</remarks>
internal static class ErrorFactory
{
    /// <summary>The references that name an order message: headerId, topic, orderId, orderUpdateId.</summary>
    public static List<Reference> OrderRefs(Order order) =>
    [
        new("headerId", order.HeaderId.ToString(CultureInfo.InvariantCulture)),
        new("topic", Vda5050Json.OrderTopic),
        new("orderId", order.OrderId),
        new("orderUpdateId", order.OrderUpdateId.ToString(CultureInfo.InvariantCulture)),
    ];

    /// <summary>A WARNING about an order, with the order's references and any extra ones.</summary>
    public static Vda5050Error ForOrder(string type, Order order, string description, params Reference[] extra)
    {
        List<Reference> refs = OrderRefs(order);
        refs.AddRange(extra);
        return new Vda5050Error { ErrorType = type, ErrorLevel = ErrorLevel.Warning, ErrorDescription = description, ErrorReferences = refs };
    }
}
