using System.Net;
using System.Net.Sockets;

namespace Clumsy.Vda5050.Tests;

/// <summary>
/// The one member of the tests' <c>TestBroker</c> that the linked <c>Mosquitto.cs</c> uses: a free
/// loopback port. (The tests' class also runs an embedded MQTTnet broker, which the benchmark does
/// not need.)
/// </summary>
internal static class TestBroker
{
    /// <summary>A port on 127.0.0.1 that was free a moment ago.</summary>
    public static int FreePort()
    {
        using var l = new TcpListener(IPAddress.Loopback, 0);
        l.Start();
        return ((IPEndPoint)l.LocalEndpoint).Port;
    }
}
