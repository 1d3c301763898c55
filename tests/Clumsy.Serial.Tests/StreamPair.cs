using System.Net.Sockets;

namespace Clumsy.Serial.Tests;

/// <summary>
/// Two connected streams over a Unix-domain socket in a temporary folder: the deterministic tests'
/// stand-in for a serial link (no traffic leaves the machine; closing one end ends the other's reads).
/// </summary>
internal sealed class StreamPair : IDisposable
{
    private readonly DirectoryInfo _dir;

    public StreamPair()
    {
        _dir = Directory.CreateTempSubdirectory("clumsy-link-");
        var endPoint = new UnixDomainSocketEndPoint(Path.Combine(_dir.FullName, "s"));
        using var listener = new Socket(AddressFamily.Unix, SocketType.Stream, ProtocolType.Unspecified);
        listener.Bind(endPoint);
        listener.Listen(1);
        var host = new Socket(AddressFamily.Unix, SocketType.Stream, ProtocolType.Unspecified);
        host.Connect(endPoint);
        Socket controller = listener.Accept();
        Host = new NetworkStream(host, ownsSocket: true);
        Controller = new NetworkStream(controller, ownsSocket: true);
    }

    /// <summary>The host's end.</summary>
    public NetworkStream Host { get; }

    /// <summary>The controller's end.</summary>
    public NetworkStream Controller { get; }

    public void Dispose()
    {
        Host.Dispose();
        Controller.Dispose();
        try
        {
            _dir.Delete(recursive: true);
        }
        catch (IOException)
        {
        }
    }
}
